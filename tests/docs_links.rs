//! The documentation stays inside the repository.
//!
//! - No Rust source under `src/`, `tests/`, `benchmarks/` or `examples/` mentions the
//!   design-notes directory the reference documentation was written from, or a Markdown
//!   file that is not in the repository. A path such as `docs/physics.md` or
//!   `tests/golden/README.md` is resolved against the repository root (a bare `README.md`
//!   too: it must exist at the root); a path starting with `./` or `../` against the file's
//!   own directory (as `include_str!` resolves it), and it must stay inside the repository.
//! - Every section of a `docs/` page named as *Section* right after the page's path (as in
//!   "docs/tracking.md, *The prior*"), in a Rust source or in a Markdown file of the
//!   repository, is a heading of that page; the index (`docs/README.md`) lists exactly the
//!   sections of the pages it links.
//! - Every relative Markdown link `[text](target)` in the repository's Markdown files
//!   resolves to a file of the repository.

use std::fs;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Files under `dir` (recursively) whose name ends with `ext`, skipping build output.
fn files_under(dir: &Path, ext: &str, out: &mut Vec<PathBuf>) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<_> = entries.map(|e| e.unwrap().path()).collect();
    entries.sort();
    for path in entries {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if path.is_dir() {
            if name != "target" && !name.starts_with('.') {
                files_under(&path, ext, out);
            }
        } else if name.ends_with(ext) {
            out.push(path);
        }
    }
}

fn rust_sources() -> Vec<PathBuf> {
    let mut out = Vec::new();
    for dir in ["src", "tests", "benchmarks", "examples", "python/src"] {
        files_under(&root().join(dir), ".rs", &mut out);
    }
    assert!(out.len() > 20, "found only {} Rust sources", out.len());
    out
}

/// The repository's own Markdown files: the top level, `docs/`, `tests/`, `tools/`.
fn markdown_files() -> Vec<PathBuf> {
    let mut out = vec![root().join("README.md")];
    for dir in [
        "docs",
        "tests",
        "tools",
        "benchmarks",
        "examples",
        "scenarios",
    ] {
        files_under(&root().join(dir), ".md", &mut out);
    }
    out
}

fn rel(path: &Path) -> String {
    path.strip_prefix(root())
        .unwrap_or(path)
        .display()
        .to_string()
}

fn is_name_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || matches!(c, '_' | '-')
}

fn is_path_char(c: char) -> bool {
    is_name_char(c) || matches!(c, '.' | '/')
}

/// The Markdown file names mentioned in `line`: every `.md` that ends a word, with the path
/// characters before it. Globs (`*.md`), format strings and URLs are not file names.
fn md_mentions(line: &str) -> Vec<String> {
    let bytes = line.as_bytes();
    let mut out = Vec::new();
    let mut from = 0;
    while let Some(pos) = line[from..].find(".md") {
        let end = from + pos + 3;
        from = end;
        if bytes
            .get(end)
            .is_some_and(|&b| (b as char).is_ascii_alphanumeric() || b == b'_')
        {
            continue; // `.mdx`, `.md_file`, ...
        }
        let start = line[..end - 3]
            .char_indices()
            .rev()
            .take_while(|&(_, c)| is_path_char(c))
            .last()
            .map_or(end - 3, |(i, _)| i);
        let token = &line[start..end];
        let stem = token.rsplit('/').next().unwrap();
        let named = stem.len() > 3 && is_name_char(stem.as_bytes()[stem.len() - 4] as char);
        if !named || line[..start].ends_with(':') {
            continue; // `*.md`, `"{name}.md"`, `x..md`, `https://host/x.md`
        }
        out.push(token.to_string());
    }
    out
}

/// Where a mentioned Markdown path points: `./` and `../` relative to the mentioning file's
/// directory, everything else relative to the repository root. `None` if it is absolute.
fn resolve(token: &str, mentioned_in: &Path) -> Option<PathBuf> {
    if token.starts_with('/') {
        return None;
    }
    if token.starts_with("./") || token.starts_with("../") {
        Some(mentioned_in.parent().unwrap().join(token))
    } else {
        Some(root().join(token))
    }
}

/// True if `path` is an existing file inside the repository.
fn inside_repository(path: &Path) -> bool {
    let root = root().canonicalize().unwrap();
    path.canonicalize()
        .is_ok_and(|p| p.is_file() && p.starts_with(&root))
}

/// The headings of a Markdown file, without their `#` marks.
fn headings(path: &Path) -> Vec<String> {
    let text = fs::read_to_string(path).unwrap_or_default();
    let mut in_code = false;
    let mut out = Vec::new();
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            in_code = !in_code;
        } else if !in_code && line.starts_with('#') {
            out.push(line.trim_start_matches('#').trim().to_string());
        }
    }
    out
}

/// The text of a file with the comment markers of Rust sources removed and its lines joined
/// by spaces, so that a reference wrapped across two comment lines reads as one; and the
/// byte offset at which every line starts in it.
fn joined(text: &str) -> (String, Vec<usize>) {
    let mut out = String::new();
    let mut starts = Vec::new();
    for line in text.lines() {
        starts.push(out.len());
        let t = line.trim_start();
        let body = ["//!", "///", "//"]
            .iter()
            .find_map(|m| t.strip_prefix(m))
            .map_or(t, |b| b.strip_prefix(' ').unwrap_or(b));
        out.push_str(body);
        out.push(' ');
    }
    (out, starts)
}

fn line_of(starts: &[usize], offset: usize) -> usize {
    starts.partition_point(|&s| s <= offset)
}

/// The references to a section of a `docs/` page that name a missing section, and those
/// that put the section in quotes (the convention is *Section*).
fn bad_section_references(path: &Path) -> Vec<String> {
    let text = fs::read_to_string(path).unwrap();
    let (text, starts) = joined(&text);
    let mut bad = Vec::new();
    let mut from = 0;
    while let Some(pos) = text[from..].find("docs/") {
        let at = from + pos;
        from = at + 5;
        let rest = &text[at..];
        let Some(ext_at) = rest.find(".md") else {
            break;
        };
        let name = &rest[5..ext_at];
        if name.is_empty() || !name.chars().all(is_name_char) {
            continue;
        }
        let after = rest[ext_at + 3..].trim_start_matches('`');
        let line = line_of(&starts, at);
        let file = root().join("docs").join(format!("{name}.md"));
        if let Some(section) = after.strip_prefix(", *") {
            let Some(end) = section.find('*') else {
                continue;
            };
            let section = &section[..end];
            if !headings(&file).iter().any(|h| h == section) {
                bad.push(format!(
                    "{}:{line}: docs/{name}.md has no section *{section}*",
                    rel(path)
                ));
            }
        } else if after.starts_with(", \"") {
            bad.push(format!(
                "{}:{line}: name a section of docs/{name}.md as *Section*, not in quotes",
                rel(path)
            ));
        }
    }
    bad
}

#[test]
fn rust_sources_mention_no_file_outside_the_repository() {
    let notes_dir = concat!("shared", "/");
    let mut bad = Vec::new();
    for path in rust_sources() {
        let text = fs::read_to_string(&path).unwrap();
        for (i, line) in text.lines().enumerate() {
            let at = format!("{}:{}", rel(&path), i + 1);
            if line.contains(notes_dir) {
                bad.push(format!(
                    "{at}: mentions `{notes_dir}`, a directory outside the repository"
                ));
            }
            for token in md_mentions(line) {
                let ok = resolve(&token, &path).is_some_and(|p| inside_repository(&p));
                if !ok {
                    bad.push(format!(
                        "{at}: `{token}` is not a file of the repository (write the path from \
                         the repository root, e.g. docs/tracking.md)"
                    ));
                }
            }
        }
    }
    assert!(
        bad.is_empty(),
        "{} mention(s) outside the repository:\n{}",
        bad.len(),
        bad.join("\n")
    );
}

#[test]
fn referenced_sections_of_docs_exist() {
    let mut bad = Vec::new();
    let mut files = rust_sources();
    files.extend(markdown_files());
    for path in &files {
        bad.extend(bad_section_references(path));
    }
    assert!(
        bad.is_empty(),
        "{} bad section reference(s):\n{}",
        bad.len(),
        bad.join("\n")
    );
}

#[test]
fn the_index_lists_sections_that_exist() {
    let index = root().join("docs/README.md");
    let text = fs::read_to_string(&index).expect("docs/README.md, the index of docs/");
    let mut bad = Vec::new();
    let mut rows = 0;
    for (i, line) in text.lines().enumerate() {
        let Some(link) = line.strip_prefix("| [").and_then(|r| r.split_once("](")) else {
            continue;
        };
        let target = link.1.split(')').next().unwrap();
        let file = root().join("docs").join(target);
        let heads = headings(&file);
        assert!(
            !heads.is_empty(),
            "docs/README.md:{}: {target} has no headings",
            i + 1
        );
        rows += 1;
        let sections = line.rsplit('|').nth(1).unwrap();
        for s in sections.split(',') {
            let s = s.trim().trim_matches('*');
            if !heads.iter().any(|h| h == s) {
                bad.push(format!(
                    "docs/README.md:{}: {target} has no section *{s}*",
                    i + 1
                ));
            }
        }
        for h in heads.iter().skip(1) {
            if !sections.contains(&format!("*{h}*")) {
                bad.push(format!(
                    "docs/README.md:{}: section *{h}* of {target} is not listed",
                    i + 1
                ));
            }
        }
    }
    assert!(rows >= 3, "the index links {rows} files");
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn markdown_links_resolve_inside_the_repository() {
    let mut bad = Vec::new();
    for path in markdown_files() {
        let text = fs::read_to_string(&path).unwrap();
        for (i, line) in text.lines().enumerate() {
            let mut from = 0;
            while let Some(pos) = line[from..].find("](") {
                let start = from + pos + 2;
                let Some(len) = line[start..].find(')') else {
                    break;
                };
                from = start + len;
                let target = line[start..start + len].split('#').next().unwrap();
                if target.is_empty() || target.contains("://") || target.starts_with("mailto:") {
                    continue;
                }
                let file = path.parent().unwrap().join(target);
                if !inside_repository(&file) {
                    bad.push(format!("{}:{}: link to {target}", rel(&path), i + 1));
                }
            }
        }
    }
    assert!(
        bad.is_empty(),
        "links that do not resolve in the repository:\n{}",
        bad.join("\n")
    );
}

/// The scanner on the mentions it must catch and the ones it must leave alone. (The
/// extension is spliced in so that this file itself names no missing file.)
#[test]
fn the_scanner_finds_what_it_should() {
    const MD: &str = ".md";
    let found = |s: String| md_mentions(&s);
    assert_eq!(
        found(format!("see tracking{MD}, and docs/physics{MD}'s frame")),
        [format!("tracking{MD}"), format!("docs/physics{MD}")]
    );
    assert_eq!(
        found(format!("(`/work/x/planning{MD}`)")),
        [format!("/work/x/planning{MD}")]
    );
    let none = format!("every docs/*{MD}, `{{name}}{MD}`, https://h.org/a/b{MD}, x{MD}x");
    assert_eq!(found(none), Vec::<String>::new());
    assert_eq!(
        found(format!("include_str!(\"../README{MD}\")")),
        [format!("../README{MD}")]
    );
    let here = root().join("src/lib.rs");
    let ok = |t: String| resolve(&t, &here).is_some_and(|p| inside_repository(&p));
    assert!(ok(format!("../README{MD}")));
    assert!(ok(format!("README{MD}")));
    assert!(ok(format!("docs/tracking{MD}")));
    assert!(!ok(format!("tracking{MD}")));
    assert!(!ok(format!("../../README{MD}")));
    assert!(resolve(&format!("/README{MD}"), &here).is_none());
}
