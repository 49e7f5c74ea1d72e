//! The mutations of the fuzz harness, driven by the files themselves (their keys, tables,
//! rows and columns), never by a list of the schema's keys: a key another change adds to a
//! shipped scenario is mutated with no change here.

use rand::{Rng, RngExt};
use rand_chacha::ChaCha8Rng;
use toml::{Table, Value};

/// One step of a path into a TOML document.
#[derive(Clone, Debug)]
pub enum Seg {
    Key(String),
    Idx(usize),
}

/// A mutated input and a description of the mutation (for the failure list and for
/// turning a failure into a named regression test).
pub struct Case {
    pub what: String,
    pub bytes: Vec<u8>,
}

fn show(p: &[Seg]) -> String {
    let mut s = String::new();
    for seg in p {
        match seg {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Seg::Idx(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// Every node of the document (tables, arrays, values), depth first.
pub fn paths(t: &Table) -> Vec<Vec<Seg>> {
    fn walk(v: &Value, p: &mut Vec<Seg>, out: &mut Vec<Vec<Seg>>) {
        out.push(p.clone());
        match v {
            Value::Table(t) => {
                for (k, v) in t {
                    p.push(Seg::Key(k.clone()));
                    walk(v, p, out);
                    p.pop();
                }
            }
            Value::Array(a) => {
                for (i, v) in a.iter().enumerate() {
                    p.push(Seg::Idx(i));
                    walk(v, p, out);
                    p.pop();
                }
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    let root = Value::Table(t.clone());
    walk(&root, &mut Vec::new(), &mut out);
    out.remove(0);
    out
}

/// The parent of `p` and the last step.
fn parent<'a>(root: &'a mut Value, p: &[Seg]) -> (&'a mut Value, Seg) {
    let mut v = root;
    for seg in &p[..p.len() - 1] {
        v = match seg {
            Seg::Key(k) => v.get_mut(k.as_str()).unwrap(),
            Seg::Idx(i) => v.get_mut(*i).unwrap(),
        };
    }
    (v, p[p.len() - 1].clone())
}

/// The edge values and wrong types every node is replaced by.
pub fn edge_values() -> Vec<(&'static str, Value)> {
    let mut t = Table::new();
    t.insert("x".into(), Value::Integer(1));
    vec![
        ("0", Value::Integer(0)),
        ("-1", Value::Integer(-1)),
        ("0.0", Value::Float(0.0)),
        ("-1.0", Value::Float(-1.0)),
        ("nan", Value::Float(f64::NAN)),
        ("inf", Value::Float(f64::INFINITY)),
        ("-inf", Value::Float(f64::NEG_INFINITY)),
        ("1e308", Value::Float(1e308)),
        ("-1e308", Value::Float(-1e308)),
        ("1e-300", Value::Float(1e-300)),
        ("i64::MAX", Value::Integer(i64::MAX)),
        ("i64::MIN", Value::Integer(i64::MIN)),
        ("1e9 (int)", Value::Integer(1_000_000_000)),
        ("string", Value::String("x".into())),
        ("empty string", Value::String(String::new())),
        ("empty array", Value::Array(vec![])),
        (
            "array",
            Value::Array(vec![Value::Float(1.0), Value::Float(2.0)]),
        ),
        ("table", Value::Table(t)),
        ("bool", Value::Boolean(true)),
    ]
}

/// Literal texts a TOML value cannot hold, spliced in for a `key = value` line's value.
const LITERALS: &[&str] = &[
    "99999999999999999999",
    "-99999999999999999999",
    "1e400",
    "0x7fffffffffffffff",
    "1979-05-27",
    "\"\\u0000\"",
    "[[1, 2], [3]]",
    "{}",
    "",
];

/// Structured mutations of a TOML document: every node replaced by every edge value,
/// deleted, and (array elements) duplicated; every `key = value` line's value replaced by
/// each literal and every line duplicated (a duplicate key or table is a syntax error).
pub fn toml_cases(text: &str) -> Vec<Case> {
    let table: Table = text.parse().expect("a shipped TOML file parses");
    let mut out = Vec::new();
    for p in paths(&table) {
        let name = show(&p);
        for (label, v) in edge_values() {
            let mut root = Value::Table(table.clone());
            let (par, last) = parent(&mut root, &p);
            match last {
                Seg::Key(k) => {
                    par.as_table_mut().unwrap().insert(k, v);
                }
                Seg::Idx(i) => par.as_array_mut().unwrap()[i] = v,
            }
            push(&mut out, format!("{name} = {label}"), &root);
        }
        let mut root = Value::Table(table.clone());
        let (par, last) = parent(&mut root, &p);
        match last {
            Seg::Key(k) => {
                par.as_table_mut().unwrap().remove(&k);
            }
            Seg::Idx(i) => {
                par.as_array_mut().unwrap().remove(i);
            }
        }
        push(&mut out, format!("{name} deleted"), &root);
        if let Seg::Idx(i) = p[p.len() - 1] {
            let mut root = Value::Table(table.clone());
            let (par, _) = parent(&mut root, &p);
            let a = par.as_array_mut().unwrap();
            let copy = a[i].clone();
            a.insert(i, copy);
            push(&mut out, format!("{name} duplicated"), &root);
        }
    }
    let lines: Vec<&str> = text.lines().collect();
    for (n, l) in lines.iter().enumerate() {
        let mut dup = lines.clone();
        dup.insert(n, l);
        out.push(Case {
            what: format!("line {} duplicated: {l}", n + 1),
            bytes: dup.join("\n").into_bytes(),
        });
        let code = l.split('#').next().unwrap_or("");
        if let Some((k, _)) = code.split_once('=') {
            for lit in LITERALS {
                let mut m = lines.clone();
                let new = format!("{k}= {lit}");
                m[n] = &new;
                out.push(Case {
                    what: format!("line {}: {}= {lit}", n + 1, k),
                    bytes: m.join("\n").into_bytes(),
                });
            }
        }
    }
    out
}

fn push(out: &mut Vec<Case>, what: String, root: &Value) {
    // A NaN or a replaced root may not serialise; such a mutation has no text to test.
    if let Ok(s) = toml::to_string(root) {
        out.push(Case {
            what,
            bytes: s.into_bytes(),
        });
    }
}

/// Byte-level cases: `n` truncations at random bytes, `n` random byte flips, `n` random
/// byte strings (some valid UTF-8, some not), the empty file.
pub fn byte_cases(text: &[u8], n: usize, rng: &mut ChaCha8Rng) -> Vec<Case> {
    let mut out = vec![Case {
        what: "empty".into(),
        bytes: Vec::new(),
    }];
    for _ in 0..n {
        let k = rng.random_range(0..text.len());
        out.push(Case {
            what: format!("truncated at byte {k}"),
            bytes: text[..k].to_vec(),
        });
    }
    for _ in 0..n {
        let mut b = text.to_vec();
        let k = rng.random_range(0..b.len());
        let v: u8 = rng.random();
        b[k] = v;
        out.push(Case {
            what: format!("byte {k} set to {v:#04x}"),
            bytes: b,
        });
    }
    for i in 0..n {
        let len = rng.random_range(0..400);
        let bytes: Vec<u8> = if i % 2 == 0 {
            (0..len).map(|_| rng.random()).collect()
        } else {
            (0..len).map(|_| rng.random_range(b' '..=b'~')).collect()
        };
        out.push(Case {
            what: format!("random bytes #{i}"),
            bytes,
        });
    }
    out
}

/// Cells spliced into a CSV.
const CELLS: &[&str] = &[
    "",
    "0",
    "-1",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e-300",
    "1e400",
    "99999999999999999999",
    "abc",
    "1,2",
    "\"",
    " 5 ",
];

/// CSV mutations, by the file's own rows and columns: `n` random cells replaced by each
/// of [`CELLS`] (the header's cells too), every row deleted and duplicated, every column
/// deleted and duplicated, two rows swapped, plus [`byte_cases`].
pub fn csv_cases(text: &str, n: usize, rng: &mut ChaCha8Rng) -> Vec<Case> {
    let rows: Vec<Vec<String>> = text
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    let join = |rows: &[Vec<String>]| {
        let mut s = rows
            .iter()
            .map(|r| r.join(","))
            .collect::<Vec<_>>()
            .join("\n");
        s.push('\n');
        s.into_bytes()
    };
    let mut out = Vec::new();
    for _ in 0..n {
        let r = if rng.random_bool(0.1) {
            0
        } else {
            rng.random_range(0..rows.len())
        };
        let c = rng.random_range(0..rows[r].len());
        for cell in CELLS {
            let mut m = rows.clone();
            m[r][c] = cell.to_string();
            out.push(Case {
                what: format!("row {r} column {c} = {cell:?}"),
                bytes: join(&m),
            });
        }
    }
    for r in 0..rows.len() {
        let mut m = rows.clone();
        m.remove(r);
        out.push(Case {
            what: format!("row {r} deleted"),
            bytes: join(&m),
        });
        let mut m = rows.clone();
        m.insert(r, rows[r].clone());
        out.push(Case {
            what: format!("row {r} duplicated"),
            bytes: join(&m),
        });
    }
    for c in 0..rows[0].len() {
        let mut m = rows.clone();
        for row in &mut m {
            if c < row.len() {
                row.remove(c);
            }
        }
        out.push(Case {
            what: format!("column {c} deleted"),
            bytes: join(&m),
        });
        let mut m = rows.clone();
        for row in &mut m {
            if c < row.len() {
                let v = row[c].clone();
                row.insert(c, v);
            }
        }
        out.push(Case {
            what: format!("column {c} duplicated"),
            bytes: join(&m),
        });
    }
    if rows.len() > 2 {
        let mut m = rows.clone();
        m.swap(1, rows.len() - 1);
        out.push(Case {
            what: "first and last rows swapped".into(),
            bytes: join(&m),
        });
    }
    out.extend(byte_cases(text.as_bytes(), n, rng));
    out
}

/// The words of an output that are not finite numbers (`NaN`, `inf`): an output must
/// have none.
pub fn non_finite_words(text: &str) -> Vec<String> {
    text.split(|c: char| c == ',' || c.is_whitespace() || c == '[' || c == ']')
        .filter(|w| {
            let l = w.to_ascii_lowercase();
            l == "nan" || l == "inf" || l == "-inf" || l == "+inf" || l == "infinity"
        })
        .map(str::to_string)
        .collect()
}

/// A deterministic sample of `k` items of `v` (all when `k >= v.len()`).
pub fn sample<T>(mut v: Vec<T>, k: usize, rng: &mut impl Rng) -> Vec<T> {
    let mut out = Vec::new();
    while out.len() < k && !v.is_empty() {
        let i = rng.random_range(0..v.len());
        out.push(v.swap_remove(i));
    }
    out
}
