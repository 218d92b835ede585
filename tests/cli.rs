//! `musclewrap eval` end to end: JSON Lines in, JSON Lines out, in order, errors on their line.

mod common;

use std::io::Write;
use std::process::{Command, Stdio};

fn eval(input: &str) -> (bool, Vec<serde_json::Value>) {
    eval_on(input, "cpu")
}

fn eval_on(input: &str, device: &str) -> (bool, Vec<serde_json::Value>) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_musclewrap"))
        .args(["eval", "-", "--device", device])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(input.as_bytes()).unwrap();
    let out = child.wait_with_output().unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(!text.contains("NaN") && !text.contains("inf"), "{text}");
    (out.status.success(), text.lines().map(|l| serde_json::from_str(l).unwrap()).collect())
}

#[test]
fn shipped_cases_evaluate_in_order_with_every_field() {
    let input = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/data/cases.jsonl")).unwrap();
    let (ok, lines) = eval(&input);
    assert!(ok);
    let ids: Vec<_> = lines.iter().map(|l| l["id"].as_str().unwrap().to_string()).collect();
    assert_eq!(ids, ["sphere-wraps", "cylinder-ccw", "cylinder-cw-over-the-top", "double", "capped", "ellipsoid"]);
    for l in &lines {
        let points = l["points"].as_array().unwrap();
        let segments = l["segments"].as_array().unwrap();
        assert_eq!(points.len(), segments.len() + 1, "{l}");
        let sum: f64 = segments.iter().map(|s| s.as_f64().unwrap()).sum();
        assert!((sum - l["length"].as_f64().unwrap()).abs() < 1e-15, "{l}");
        assert_eq!(l["status"], "wrapped", "{l}");
        assert_eq!(l["pierces"], false, "{l}");
    }
    assert_eq!(lines[3]["active"], serde_json::json!([true, true]));
    assert_eq!(lines[3]["converged"], true);
    assert!(lines[3]["iterations"].as_u64().is_some());
    assert_eq!(lines[4]["fallback"], false);
    assert_eq!(lines[5]["converged"], true);
    assert!(lines[5]["iterations"].as_u64().unwrap() > 0);
    assert!(lines[0].get("iterations").is_none(), "closed-form sets carry no iteration count");
}

#[test]
fn a_bad_line_gets_an_error_line_and_the_run_goes_on() {
    let input = concat!(
        "{\"id\": 7, \"obstacle\": {\"type\": \"sphere\", \"radius\": 0}, \"p\": [2, 0, 0], \"s\": [-2, 0, 0]}\n",
        "this is not json\n",
        "\n",
        "{\"id\": \"x\", \"obstacle\": {\"type\": \"torus\", \"radius\": 1}, \"p\": [2, 0, 0], \"s\": [-2, 0, 0]}\n",
        "{\"id\": \"y\", \"obstacle\": {\"type\": \"cylinder\", \"radius\": 1, \"frame\": {\"z\": [0, 0, 2]}}, \"p\": [2, 0, 0], \"s\": [-2, 0, 0]}\n",
        "{\"id\": \"z\", \"obstacle\": {\"type\": \"cylinder\", \"radius\": 1}, \"p\": [2, 0], \"s\": [-2, 0, 0]}\n",
        "{\"id\": \"e\", \"obstacle\": {\"type\": \"ellipsoid\", \"radii\": [1, 0, 1]}, \"p\": [2, 0, 0], \"s\": [-2, 0, 0]}\n",
        "{\"id\": \"ok\", \"obstacle\": {\"type\": \"cylinder\", \"radius\": 1}, \"p\": [0.5, 0, 0], \"s\": [-2, 0, 0]}\n",
    );
    let (ok, lines) = eval(input);
    assert!(!ok, "exit code must be non-zero when a line failed");
    assert_eq!(lines.len(), 7);
    let err = |i: usize| lines[i]["error"].as_str().unwrap().to_string();
    assert_eq!(lines[0]["id"], 7);
    assert!(err(0).contains("obstacle.radius = 0"), "{}", err(0));
    assert!(lines[1]["id"].is_null());
    assert!(err(2).contains("obstacle.type = torus"), "{}", err(2));
    assert!(err(3).contains("obstacle.frame.z"), "{}", err(3));
    assert!(err(4).contains("p = [2,0]"), "{}", err(4));
    assert!(err(5).contains("obstacle.radii[1] = 0"), "{}", err(5));
    assert_eq!(lines[6]["status"], "inside");
    assert_eq!(lines[6]["length"], 2.5);
}

#[test]
fn eval_on_the_gpu_gives_the_same_format_and_lengths_within_f32() {
    if common::gpu_or_skip("eval_on_the_gpu_gives_the_same_format_and_lengths_within_f32").is_none() {
        return;
    }
    let input = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/data/cases.jsonl")).unwrap();
    let (ok, gpu) = eval_on(&input, "gpu");
    let (_, cpu) = eval(&input);
    assert!(ok);
    assert_eq!(gpu.len(), cpu.len());
    for (g, c) in gpu.iter().zip(&cpu) {
        assert_eq!(g["id"], c["id"]);
        assert_eq!(g["status"], c["status"]);
        let keys = |v: &serde_json::Value| v.as_object().unwrap().keys().cloned().collect::<Vec<_>>();
        assert_eq!(keys(g), keys(c), "same fields");
        let (lg, lc) = (g["length"].as_f64().unwrap(), c["length"].as_f64().unwrap());
        assert!((lg - lc).abs() <= 1e-5 * lc, "{}: {lg} vs {lc}", g["id"]);
    }
}

/// What the fuzzer's malformed lines got: NaN, Infinity and 1e400 literals gave `id: null` and
/// no field; a byte-order mark failed the first case; CR-only line ends merged cases; an error
/// echoed a huge value whole. Each now gets its own line, naming the field, with the id.
#[test]
fn malformed_numbers_and_line_ends_get_a_line_each_that_names_the_field() {
    let sphere = r#""obstacle": {"type": "sphere", "radius": 1}"#;
    let input = format!(
        "\u{feff}{{\"id\": \"bom\", {sphere}, \"p\": [-2, 0.1, 0], \"s\": [2, 0.1, 0]}}\r\
         {{\"id\": 1e400, {sphere}, \"p\": [1, Infinity, 0], \"s\": [2, 0, 0]}}\r\
         {{\"id\": \"big\", {sphere}, \"p\": [1e400, 0, 0], \"s\": [2, 0, 0]}}\r\n\
         {{\"id\": \"neg\", {sphere}, \"p\": [0, 0, 0], \"s\": [2, -Infinity, 0]}}\n\
         {{\"id\": \"ok\", {sphere}, \"p\": [-2, 0.1, 0], \"s\": [2, 0.1, 0]}}\n"
    );
    let (ok, lines) = eval(&input);
    assert!(!ok);
    let ids: Vec<String> = lines.iter().map(|l| l["id"].as_str().unwrap().to_string()).collect();
    assert_eq!(ids, ["bom", "1e400", "big", "neg", "ok"]);
    assert_eq!(lines[0]["status"], "wrapped", "the byte-order mark is skipped");
    assert_eq!(lines[1]["error"], "p[1] = Infinity: must be a finite number");
    assert_eq!(lines[2]["error"], "p[0] = 1e400: must be a finite number");
    assert_eq!(lines[3]["error"], "s[1] = -Infinity: must be a finite number");
    assert_eq!(lines[4]["status"], "wrapped");
    // An offending value is echoed in a few hundred characters, not whole.
    let huge = format!("[{}]", vec!["1"; 200_000].join(","));
    let (_, lines) = eval(&format!("{{\"id\": 1, {sphere}, \"p\": {huge}, \"s\": [2, 0, 0]}}\n"));
    let error = lines[0]["error"].as_str().unwrap();
    assert!(error.starts_with("p = [1,1,") && error.len() < 400, "{error}");
    // An ellipsoid's frame needs its x with its z: the semi-axes lie along both.
    let (_, lines) = eval(
        "{\"id\": 2, \"obstacle\": {\"type\": \"ellipsoid\", \"radii\": [1, 2, 3], \"frame\": {\"z\": [0, 1, 0]}}, \"p\": [3, 0, 0], \"s\": [-3, 0, 0]}\n",
    );
    assert_eq!(
        lines[0]["error"],
        "obstacle.frame.x = missing: an ellipsoid's semi-axes lie along its frame's x, y and z: give x with z"
    );
}

/// The fuzzer's ellipsoid case that panicked and lost the whole run: P, the centre and S on
/// its long axis. It wraps, and the lines after it are answered.
#[test]
fn a_collinear_ellipsoid_case_wraps_and_the_run_goes_on() {
    let input = concat!(
        r#"{"id":"p","obstacle":{"type":"ellipsoid","radii":[1,1,9.38]},"p":[0,0,469],"s":[0,0,-469]}"#,
        "\n",
        r#"{"id":"next","obstacle":{"type":"sphere","radius":1},"p":[-2,0.1,0],"s":[2,0.1,0]}"#,
        "\n"
    );
    let (ok, lines) = eval(input);
    assert!(ok, "{lines:?}");
    assert_eq!(lines[0]["status"], "wrapped");
    assert_eq!(lines[0]["converged"], true);
    assert_eq!(lines[1]["id"], "next");
}
