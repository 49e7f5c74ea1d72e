//! The README's code snippets that are compiled doctests elsewhere are the same text.

const README: &str = include_str!("../README.md");
const REGRESSION: &str = include_str!("../src/regression.rs");

/// The visible lines of the first ```rust block of the module docs of `src` (a doctest:
/// lines starting with `# ` are hidden).
fn doctest_visible_lines(src: &str) -> Vec<&str> {
    let doc: Vec<&str> = src
        .lines()
        .take_while(|l| l.starts_with("//!"))
        .map(|l| l.strip_prefix("//! ").unwrap_or(&l[3..]))
        .collect();
    let start = doc
        .iter()
        .position(|l| l.starts_with("```rust"))
        .expect("a ```rust block in the module docs")
        + 1;
    let end = start
        + doc[start..]
            .iter()
            .position(|l| l.starts_with("```"))
            .unwrap();
    doc[start..end]
        .iter()
        .copied()
        .filter(|l| !(l.starts_with("# ") || *l == "#"))
        .collect()
}

/// The lines of the README's ```rust block under `heading`.
fn readme_block(heading: &str) -> Vec<&'static str> {
    let at = README.find(heading).expect("heading in README");
    let lines: Vec<&str> = README[at..].lines().collect();
    let start = lines.iter().position(|l| l.starts_with("```rust")).unwrap() + 1;
    let end = start
        + lines[start..]
            .iter()
            .position(|l| l.starts_with("```"))
            .unwrap();
    assert!(
        !lines[start - 1].contains("ignore"),
        "the README's regression snippet must not be marked ignore"
    );
    lines[start..end].to_vec()
}

#[test]
fn the_readme_regression_snippet_is_the_regression_modules_doctest() {
    let doc = doctest_visible_lines(REGRESSION);
    let readme = readme_block("## Writing your own statistical regression tests");
    assert!(doc.len() > 5, "{doc:?}");
    assert_eq!(
        readme, doc,
        "README.md and the doctest of src/regression.rs differ"
    );
}
