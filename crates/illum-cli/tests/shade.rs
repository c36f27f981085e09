//! `illum shade` as a user runs it: JSON in on stdin or from a file, JSON out, exit codes.

use serde_json::Value;
use std::io::Write;
use std::process::{Command, Output, Stdio};

fn shade(args: &[&str], stdin: &str) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_illum"))
        .arg("shade")
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("cannot run illum");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(stdin.as_bytes())
        .unwrap();
    child.wait_with_output().unwrap()
}

/// The error message on stderr as one line: miette wraps long messages and draws a gutter.
fn message(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr)
        .lines()
        .map(|l| l.trim().trim_start_matches(['×', '│']).trim())
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join(" ")
}

/// Light 0 head-on (GL's defaults otherwise): lit = a_m·a_cs + d_m·d_l·1 + s_m·s_l·1^s
/// = 0.2·0.2 + 0.5·1 + 0.25·1 = 0.79 in r; alpha = the diffuse alpha 0.5. Linear fog 0..10 at
/// |z| = 5: f = 0.5, fog colour (0, 0, 1) → color.r = 0.395, color.b = 0.5·0.79 + 0.5 = 0.895.
const CASE: &str = r#"{"name": "head-on",
  "material": {"diffuse": [0.5, 0.5, 0.5, 0.5], "specular": [0.25, 0.25, 0.25, 1], "shininess": 10},
  "lights": [{}],
  "fog": {"mode": "linear", "start": 0, "end": 10, "color": [0, 0, 1, 1]},
  "vertices": [{"position": [0, 0, -5], "normal": [0, 0, 1]}]}"#;

fn check_output(o: &Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out: Value = serde_json::from_slice(&o.stdout).expect("the output is JSON");
    let case = &out["cases"][0];
    assert_eq!(case["name"], "head-on");
    let v = &case["vertices"][0];
    let f = |key: &str, i: usize| v[key][i].as_f64().unwrap();
    for (key, i, want) in [
        ("lit", 0, 0.79),
        ("lit", 3, 0.5),
        ("color", 0, 0.395),
        ("color", 2, 0.895),
        ("color", 3, 0.5),
    ] {
        assert!(
            (f(key, i) - want).abs() < 1e-6,
            "{key}[{i}] = {}",
            f(key, i)
        );
    }
    assert_eq!(out["cases"].as_array().unwrap().len(), 1);
}

#[test]
fn a_case_on_stdin_gives_json_on_stdout() {
    check_output(&shade(&[], CASE));
    check_output(&shade(&["-"], &format!(r#"{{"cases": [{CASE}]}}"#)));
}

#[test]
fn a_case_from_a_file() {
    let dir = std::env::temp_dir().join(format!("illum-shade-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("case.json");
    std::fs::write(&path, CASE).unwrap();
    check_output(&shade(&[path.to_str().unwrap()], ""));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_case_exits_2_naming_the_case_and_the_key() {
    let bad = r#"{"cases": [{"vertices": [{"position": [0, 0, -1]}]},
                 {"name": "too sharp", "lights": [{"spot_cutoff": 95}], "vertices": [{"position": [0, 0, -1]}]}]}"#;
    let o = shade(&[], bad);
    assert_eq!(o.status.code(), Some(2));
    assert!(o.stdout.is_empty(), "nothing on stdout for bad input");
    let err = message(&o);
    assert!(
        err.contains(r#"case 1 ("too sharp"): lights[0].spot_cutoff = 95 is outside [0, 90] and not 180 (GL_INVALID_VALUE)"#),
        "{err}"
    );
}

#[test]
fn malformed_json_exits_2_with_line_and_column() {
    let o = shade(&[], "{\"cases\": [\n  {\"vertices\": ]\n]}");
    assert_eq!(o.status.code(), Some(2));
    let err = message(&o);
    assert!(err.contains("<stdin>: line 2 column 16: "), "{err}");
    let o = shade(&["/nonexistent/cases.json"], "");
    assert_eq!(o.status.code(), Some(2));
}
