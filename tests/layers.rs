//! The library's import graph follows the data flow (the layer table of the crate docs,
//! `src/lib.rs`): a top-level module may reference, through `crate::<module>` in `use` lines
//! or in paths, only modules of a lower layer (or itself). Every `src/**/*.rs` file of the
//! library is read (not the binary: `src/main.rs`, `src/cli/`, `src/bin/`); comments, string
//! and character literals are blanked first, so docs may mention any module.
//!
//! A failure names the file and line of each reference that points up (or sideways within a
//! layer), and any top-level module of `src/lib.rs` missing from the table, so that a new
//! module cannot dodge the check.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The layers, bottom first (the crate docs' data-flow table): a label and its modules. The
/// ground floor has one order inside it: `error` lies beneath the other four (`csvio`
/// returns its errors), so it is listed as a layer of its own.
const LAYERS: &[(&str, &[&str])] = &[
    ("0 (ground floor: error)", &["error"]),
    (
        "0 (ground floor)",
        &["units", "quadrature", "fastmath", "csvio", "limits"],
    ),
    ("1", &["scenario"]),
    ("2", &["ship"]),
    ("3", &["cable"]),
    ("4", &["sensor"]),
    ("5", &["tracking"]),
    ("6", &["metrics"]),
    ("7", &["engagement"]),
    ("8", &["planner"]),
    ("9", &["montecarlo", "recorded"]),
    ("10", &["regression"]),
    ("11", &["report"]),
];

/// The rank of `module` (its index in [`LAYERS`]) and its layer's label.
fn layer_of(module: &str) -> Option<(usize, &'static str)> {
    LAYERS
        .iter()
        .position(|(_, ms)| ms.contains(&module))
        .map(|r| (r, LAYERS[r].0))
}

/// `text` with the contents of comments (line, block, nested block), string literals (plain,
/// byte, raw with any number of `#`) and character literals replaced by spaces; newlines are
/// kept so line numbers stay right. Lifetimes (`'a`) are left alone.
fn blank_non_code(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let blank = |ch: char| if ch == '\n' { '\n' } else { ' ' };
    let mut i = 0;
    while i < c.len() {
        let next = c.get(i + 1).copied();
        if c[i] == '/' && next == Some('/') {
            while i < c.len() && c[i] != '\n' {
                out.push(' ');
                i += 1;
            }
        } else if c[i] == '/' && next == Some('*') {
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    out.push_str("  ");
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    out.push_str("  ");
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    out.push(blank(c[i]));
                    i += 1;
                }
            }
        } else if c[i] == 'r'
            && (next == Some('"') || next == Some('#'))
            && !(i > 0 && (c[i - 1].is_alphanumeric() || c[i - 1] == '_'))
        {
            // Raw string r#"..."#: count the hashes, then find `"` followed by as many.
            let mut j = i + 1;
            let mut hashes = 0;
            while j < c.len() && c[j] == '#' {
                hashes += 1;
                j += 1;
            }
            if j < c.len() && c[j] == '"' {
                for _ in i..=j {
                    out.push(' ');
                }
                i = j + 1;
                while i < c.len() {
                    if c[i] == '"' && (1..=hashes).all(|k| c.get(i + k) == Some(&'#')) {
                        for _ in 0..=hashes {
                            out.push(' ');
                        }
                        i += hashes + 1;
                        break;
                    }
                    out.push(blank(c[i]));
                    i += 1;
                }
            } else {
                out.push(c[i]);
                i += 1;
            }
        } else if c[i] == '"' {
            out.push(' ');
            i += 1;
            while i < c.len() && c[i] != '"' {
                if c[i] == '\\' && i + 1 < c.len() {
                    out.push(' ');
                    out.push(blank(c[i + 1]));
                    i += 2;
                } else {
                    out.push(blank(c[i]));
                    i += 1;
                }
            }
            out.push(' ');
            i += 1;
        } else if c[i] == '\'' && (next == Some('\\') || c.get(i + 2) == Some(&'\'')) {
            // A character literal ('x', '\n', '\u{..}'); a lifetime has no closing quote.
            out.push(' ');
            i += 1;
            if c.get(i) == Some(&'\\') {
                out.push(' ');
                i += 1;
            }
            while i < c.len() && c[i] != '\'' {
                out.push(' ');
                i += 1;
            }
            out.push(' ');
            i += 1;
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

fn is_ident_char(ch: char) -> bool {
    ch.is_alphanumeric() || ch == '_'
}

/// The leading identifier of `s` after whitespace.
fn leading_ident(s: &[char]) -> String {
    s.iter()
        .skip_while(|ch| ch.is_whitespace())
        .take_while(|&&ch| is_ident_char(ch))
        .collect()
}

/// Every `crate::NAME` in `code` (already blanked) as (1-based line, NAME); a group
/// `crate::{a::x, b, self}` gives one entry per item (`self` is dropped).
fn crate_refs(code: &str) -> Vec<(usize, String)> {
    let c: Vec<char> = code.chars().collect();
    let pat: Vec<char> = "crate::".chars().collect();
    let mut refs = Vec::new();
    let mut line = 1;
    let mut i = 0;
    while i < c.len() {
        if c[i] == '\n' {
            line += 1;
        }
        let starts =
            c[i..].starts_with(&pat) && !(i > 0 && (is_ident_char(c[i - 1]) || c[i - 1] == '$'));
        if !starts {
            i += 1;
            continue;
        }
        let mut j = i + pat.len();
        while j < c.len() && c[j].is_whitespace() {
            j += 1;
        }
        if c.get(j) == Some(&'{') {
            // Items at depth 1, split at commas; each item's leading identifier.
            let mut depth = 0;
            let mut item_start = j + 1;
            let mut item_line = line;
            let mut k = j;
            let mut l = line;
            while k < c.len() {
                match c[k] {
                    '{' => depth += 1,
                    '}' | ',' if depth == 1 => {
                        let name = leading_ident(&c[item_start..k]);
                        if !name.is_empty() && name != "self" {
                            refs.push((item_line, name));
                        }
                        item_start = k + 1;
                        item_line = l;
                        if c[k] == '}' {
                            break;
                        }
                    }
                    '}' => depth -= 1,
                    '\n' => {
                        l += 1;
                        if c[item_start..k].iter().all(|ch| ch.is_whitespace()) {
                            item_line = l;
                        }
                    }
                    _ => {}
                }
                k += 1;
            }
        } else {
            let name = leading_ident(&c[j..]);
            if !name.is_empty() {
                refs.push((line, name));
            }
        }
        i += pat.len();
    }
    refs
}

/// The top-level modules declared in `src/lib.rs` (`mod x;`, `pub mod x;`, ...).
fn lib_modules(lib: &str) -> Vec<String> {
    blank_non_code(lib)
        .lines()
        .filter_map(|l| {
            let words: Vec<&str> = l.split_whitespace().collect();
            let m = words.iter().position(|w| *w == "mod")?;
            let name = words.get(m + 1)?.strip_suffix(';')?;
            Some(name.to_string())
        })
        .collect()
}

/// Names the crate root re-exports (`pub use error::{Error, Result};`), mapped to the module
/// they come from.
fn root_reexports(lib: &str) -> BTreeMap<String, String> {
    let mut map = BTreeMap::new();
    for l in blank_non_code(lib).lines() {
        let Some(rest) = l.trim().strip_prefix("pub use ") else {
            continue;
        };
        let rest = rest.trim_end_matches(';');
        let Some((module, items)) = rest.split_once("::") else {
            continue;
        };
        let items = items.trim_start_matches('{').trim_end_matches('}');
        for item in items.split(',') {
            let name = item.split_whitespace().last().unwrap_or("").to_string();
            if !name.is_empty() {
                map.insert(name, module.trim().to_string());
            }
        }
    }
    map
}

/// The violations in one file of module `module`: references to a module of the same or a
/// higher layer, or to a name that is neither a module nor a root re-export.
fn violations(
    file: &str,
    module: &str,
    text: &str,
    modules: &[String],
    reexports: &BTreeMap<String, String>,
) -> Vec<String> {
    let Some((own, own_label)) = layer_of(module) else {
        return vec![format!(
            "{file}: module `{module}` is not in the layer table"
        )];
    };
    let mut out = Vec::new();
    for (line, name) in crate_refs(&blank_non_code(text)) {
        let target = if modules.contains(&name) {
            name.clone()
        } else if let Some(m) = reexports.get(&name) {
            m.clone()
        } else {
            out.push(format!(
                "{file}:{line}: `crate::{name}` is neither a top-level module nor a \
                 re-export of src/lib.rs"
            ));
            continue;
        };
        if target == module {
            continue;
        }
        match layer_of(&target) {
            Some((rank, _)) if rank < own => {}
            Some((rank, label)) => out.push(format!(
                "{file}:{line}: `{module}` (layer {own_label}) references `crate::{name}` \
                 (module `{target}`, layer {label}){}",
                if rank == own {
                    ": same layer, other module"
                } else {
                    ": a layer above"
                }
            )),
            None => out.push(format!(
                "{file}:{line}: `crate::{name}`: module `{target}` is not in the layer table"
            )),
        }
    }
    out
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("reading {}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn no_module_references_a_module_above_it() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let lib = std::fs::read_to_string(src.join("lib.rs")).expect("src/lib.rs");
    let modules = lib_modules(&lib);
    let reexports = root_reexports(&lib);
    assert!(
        modules.len() >= 10 && reexports.contains_key("Error"),
        "the scan of src/lib.rs found too little: modules {modules:?}, re-exports \
         {reexports:?}"
    );
    let mut problems: Vec<String> = modules
        .iter()
        .filter(|m| layer_of(m).is_none())
        .map(|m| format!("src/lib.rs: top-level module `{m}` is not in the layer table"))
        .collect();
    for (_, ms) in LAYERS {
        for m in *ms {
            if !modules.iter().any(|x| x == m) {
                problems.push(format!(
                    "the layer table names `{m}`, which src/lib.rs does not declare"
                ));
            }
        }
    }
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut scanned = 0;
    for path in files {
        let rel = path.strip_prefix(&src).expect("under src");
        let first = rel
            .components()
            .next()
            .expect("non-empty")
            .as_os_str()
            .to_string_lossy()
            .to_string();
        let module = first.strip_suffix(".rs").unwrap_or(&first).to_string();
        if matches!(module.as_str(), "lib" | "main" | "cli" | "bin") {
            continue;
        }
        let text = std::fs::read_to_string(&path).expect("readable source");
        let name = format!("src/{}", rel.display());
        problems.extend(violations(&name, &module, &text, &modules, &reexports));
        scanned += 1;
    }
    assert!(scanned >= modules.len(), "only {scanned} files scanned");
    assert!(
        problems.is_empty(),
        "the import graph points up the data flow:\n{}",
        problems.join("\n")
    );
}

// The scanner itself, on snippets whose answers are known.

#[test]
fn the_scanner_sees_uses_paths_and_groups_but_not_comments_or_strings() {
    let code = "use crate::units;\n\
                // crate::report in a comment\n\
                /* crate::report /* nested */ crate::report */\n\
                let s = \"crate::report\"; let r = r#\"crate::report\"#; let c = '\"';\n\
                fn f<'a>(x: &'a crate::ship::ShipState) -> crate::Result<()> { todo!() }\n\
                use crate::{\n    cable::{self, ChainModel},\n    self,\n    sensor,\n};\n\
                macro_rules! m { () => { $crate::report::x() }; }\n";
    let refs = crate_refs(&blank_non_code(code));
    let expect: Vec<(usize, String)> = [
        (1, "units"),
        (5, "ship"),
        (5, "Result"),
        (7, "cable"),
        (9, "sensor"),
    ]
    .iter()
    .map(|(l, n)| (*l, n.to_string()))
    .collect();
    assert_eq!(refs, expect);
}

#[test]
fn an_upward_or_sideways_reference_is_reported_with_file_and_line() {
    let lib = "pub mod cable;\npub mod scenario;\npub mod error;\npub mod montecarlo;\n\
               pub mod recorded;\npub use error::{Error, Result};\n";
    let modules = lib_modules(lib);
    let reexports = root_reexports(lib);
    assert_eq!(
        modules,
        ["cable", "scenario", "error", "montecarlo", "recorded"]
    );
    assert_eq!(reexports.get("Result").map(String::as_str), Some("error"));
    let v = |module: &str, text: &str| violations("f.rs", module, text, &modules, &reexports);
    assert!(
        v(
            "cable",
            "use crate::scenario::X;\nfn f() -> crate::Result<()> {}"
        )
        .is_empty()
    );
    assert!(v("scenario", "use crate::scenario::X;").is_empty());
    let up = v("scenario", "\n\nuse crate::cable::DragLaw;");
    assert_eq!(up.len(), 1);
    assert!(up[0].starts_with("f.rs:3: "), "{up:?}");
    assert_eq!(v("montecarlo", "crate::recorded::x();").len(), 1);
    assert_eq!(v("cable", "crate::nowhere::x();").len(), 1);
    assert_eq!(v("newcomer", "").len(), 1);
}
