//! Every public field of the library holding an angle (a heading, course, bearing, link
//! angle or direction) says its convention in its doc: mathematical radians
//! (counter-clockwise from east) inside, nautical degrees (clockwise from north) at the
//! interfaces. Spreads and magnitudes (standard deviations, course changes, rates,
//! differences) have no direction and are not checked.

use std::path::Path;

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// Whether a field name holds a direction-like angle (`q`: the link coordinates of the
/// cable's simulations, a `Vec<f64>` under `src/cable`).
fn is_angle(name: &str, ty_is_vec: bool, in_cable: bool) -> bool {
    let ty_is_vec = ty_is_vec && in_cable;
    let direction = ["heading", "course", "bearing", "theta", "toward"]
        .iter()
        .any(|w| name.contains(w))
        || name == "q" && ty_is_vec;
    let spread = ["sd", "sigma", "change", "rate", "diff", "step", "dot"]
        .iter()
        .any(|w| name.contains(w))
        || name == "grid_courses";
    direction && !spread
}

#[test]
fn public_angle_fields_say_their_convention() {
    let mut files = Vec::new();
    rust_files(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("src"),
        &mut files,
    );
    files.sort();
    let mut checked = 0;
    let mut missing = Vec::new();
    for f in &files {
        if f.components().any(|c| c.as_os_str() == "cli") {
            continue; // the binary's flags, documented by --help
        }
        let text = std::fs::read_to_string(f).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        for (i, l) in lines.iter().enumerate() {
            let t = l.trim();
            let Some(rest) = t.strip_prefix("pub ") else {
                continue;
            };
            let Some((name, ty)) = rest.split_once(':') else {
                continue;
            };
            let numeric = ["f64", "Vec<f64>", "Option<f64>", "Option<Vec<f64>>"]
                .iter()
                .any(|n| ty.trim().trim_end_matches(',') == *n);
            let in_cable = f.components().any(|c| c.as_os_str() == "cable");
            let is_vec = ty.trim().trim_end_matches(',') == "Vec<f64>";
            if !numeric || !is_angle(name, is_vec, in_cable) || name.contains(' ') {
                continue;
            }
            let doc: String = lines[..i]
                .iter()
                .rev()
                .map(|l| l.trim())
                .take_while(|l| l.starts_with("///") || l.starts_with("#["))
                .collect::<Vec<_>>()
                .join(" ");
            checked += 1;
            if !(doc.contains("mathematical") || doc.contains("nautical")) {
                missing.push(format!("{}:{}: {name}", f.display(), i + 1));
            }
        }
    }
    assert!(
        checked >= 15,
        "only {checked} angle fields found: the scan is broken"
    );
    assert!(
        missing.is_empty(),
        "public angle fields whose docs name no convention (mathematical radians or nautical \
         degrees):\n{}",
        missing.join("\n")
    );
}
