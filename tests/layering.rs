//! The layout holds (docs/architecture.md): each top-level module of src/ is one stop on the
//! data's way and imports only from earlier stops (so no cycle can form); no file holds more
//! than 500 lines of code before its unit tests; and nothing prints outside main.rs and
//! src/commands/.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The stops in order; a module may import those of a lower rank, never its own or a higher one
/// (modules of one rank know nothing of each other).
const STOPS: &[(&str, usize)] = &[
    ("error", 0),
    ("numeric", 0),
    ("frame", 1),
    ("codes", 1),
    ("fit", 2),
    ("wrap", 2),
    ("model", 3),
    ("kinematics", 4),
    ("poses", 5),
    ("evaluate", 6),
    ("output", 7),
    ("sweep", 8),
    ("merge", 8),
    ("bench", 8),
    ("compare", 8),
    ("commands", 9),
];

const MAX_LINES: usize = 500;

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        let path = entry.path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The code of a file before its unit tests (`#[cfg(test)] mod tests`), which may reach anywhere.
fn code(text: &str) -> &str {
    match text.find("#[cfg(test)]\nmod tests") {
        Some(i) => &text[..i],
        None => text,
    }
}

/// The top-level modules a piece of code names through `crate::x` paths, `use crate::{x, y}`
/// lists included.
fn targets(code: &str) -> BTreeSet<String> {
    let ident = |s: &str| -> String { s.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect() };
    let mut out = BTreeSet::new();
    for (i, _) in code.match_indices("crate::") {
        let before = code[..i].chars().next_back();
        if before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_') {
            continue; // `musclewrap::crate::` never, but `my_crate::` is not ours
        }
        let rest = &code[i + "crate::".len()..];
        if let Some(list) = rest.strip_prefix('{') {
            // The items of the list at its own depth: `a, b::c, d::{e, f}`.
            let (mut depth, mut item) = (1, String::new());
            for c in list.chars() {
                match c {
                    '{' => depth += 1,
                    '}' => depth -= 1,
                    ',' if depth == 1 => {
                        out.insert(ident(item.trim()));
                        item.clear();
                        continue;
                    }
                    _ => {}
                }
                if depth == 0 {
                    break;
                }
                if depth == 1 {
                    item.push(c);
                }
            }
            out.insert(ident(item.trim()));
        } else {
            out.insert(ident(rest));
        }
    }
    out.remove("");
    out.remove("self");
    out
}

#[test]
fn each_stop_imports_only_from_earlier_stops() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let rank: BTreeMap<&str, usize> = STOPS.iter().copied().collect();
    let mut wrong = Vec::new();
    let mut seen = BTreeSet::new();
    for f in &files {
        let rel = f.strip_prefix(&src).unwrap().to_string_lossy().replace('\\', "/");
        let top = rel.split('/').next().unwrap().trim_end_matches(".rs").to_string();
        if top == "main" || top == "lib" {
            continue;
        }
        let Some(&own) = rank.get(top.as_str()) else {
            wrong.push(format!("{rel}: module {top} is no stop of docs/architecture.md"));
            continue;
        };
        seen.insert(top.clone());
        let text = std::fs::read_to_string(f).unwrap();
        for t in targets(code(&text)) {
            match rank.get(t.as_str()) {
                Some(&r) if t == top || r < own => {}
                Some(&r) => wrong.push(format!("{rel} ({top}, stop {own}) imports {t} (stop {r})")),
                None => wrong.push(format!("{rel} imports crate::{t}, which is no stop")),
            }
        }
    }
    assert!(wrong.is_empty(), "arrows back up or sideways:\n{}", wrong.join("\n"));
    let stops: BTreeSet<String> = STOPS.iter().map(|(s, _)| s.to_string()).collect();
    assert_eq!(seen, stops, "every stop exists in src/");
}

#[test]
fn no_file_is_longer_than_500_lines_of_code() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let long: Vec<String> = files
        .iter()
        .filter_map(|f| {
            let n = code(&std::fs::read_to_string(f).unwrap()).lines().count();
            (n > MAX_LINES).then(|| format!("{} {n}", f.display()))
        })
        .collect();
    assert!(long.is_empty(), "files over {MAX_LINES} lines of code: {long:?}");
}

#[test]
fn only_the_commands_print() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let printing: Vec<String> = files
        .iter()
        .filter(|f| {
            let rel = f.strip_prefix(&src).unwrap().to_string_lossy().replace('\\', "/");
            !(rel == "main.rs" || rel.starts_with("commands/"))
        })
        .filter(|f| {
            let text = std::fs::read_to_string(f).unwrap();
            ["println!", "eprintln!", "print!", "eprint!", "dbg!"].iter().any(|m| code(&text).contains(m))
        })
        .map(|f| f.display().to_string())
        .collect();
    assert!(printing.is_empty(), "library files that print: {printing:?}");
}

#[test]
fn the_import_parser_sees_lists_and_paths() {
    let t = targets("use crate::{a, b::c, d::{e, f}};\nfn x() { crate::g::h(); other_crate::i(); }");
    assert_eq!(t, ["a", "b", "d", "g"].iter().map(|s| s.to_string()).collect());
}
