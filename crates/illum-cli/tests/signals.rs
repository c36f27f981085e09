//! Interrupted renders: SIGINT stops a long render promptly, exits 130 and writes nothing;
//! SIGKILL, at whatever moment, leaves the destination absent or the previous file intact,
//! never part of a PNG. (Unix only: the signals are sent with `kill`.)
#![cfg(unix)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// A render of several seconds even in an optimised build on a fast machine: 4000 × 4000
/// pixels, 6 × 6 samples, with shadows (about 1.2 billion rays); each row is a small fraction
/// of a second, so cancellation between rows is prompt.
const LONG: &str = r#"
[image]
width = 4000
height = 4000
samples = 6
[shading]
shadows = true
[[light]]
kind = "point"
position = [-10, 10, 10]
[[object]]
kind = "sphere"
center = [0, 0, 0]
radius = 1
[[object]]
kind = "plane"
point = [0, -1, 0]
normal = [0, 1, 0]
"#;

const PREVIOUS: &[u8] = b"the previous file, which must survive byte for byte";

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("illum-signals-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("long.toml"), LONG).unwrap();
    d
}

fn start(dir: &Path, scene: &str, out: &str) -> Child {
    Command::new(env!("CARGO_BIN_EXE_illum"))
        .args(["render", scene, "-o", out, "--quiet"])
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("cannot run illum")
}

fn signal(child: &Child, name: &str) {
    let ok = Command::new("kill")
        .args([&format!("-{name}"), &child.id().to_string()])
        .status()
        .expect("cannot run kill")
        .success();
    assert!(ok, "kill -{name} failed");
}

/// Wait for `child` at most `limit`; its status and how long it took.
fn wait_at_most(child: &mut Child, limit: Duration) -> (ExitStatus, Duration) {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return (status, start.elapsed());
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("illum did not exit within {limit:?} of the signal");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// The names of the temporary files in `dir` (`.NAME.PID.tmp`).
fn temporaries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.starts_with('.') && n.ends_with(".tmp"))
        .collect()
}

/// Let the render get going (past parsing, into the rows), checking that it is still running.
fn let_it_run(child: &mut Child) {
    std::thread::sleep(Duration::from_millis(700));
    assert!(
        child.try_wait().unwrap().is_none(),
        "the long render finished too early to be interrupted"
    );
}

#[test]
fn sigint_stops_a_long_render_promptly_with_130_and_writes_nothing() {
    for previous in [Some(PREVIOUS), None] {
        let d = temp_dir(if previous.is_some() {
            "int-prev"
        } else {
            "int-none"
        });
        let out = d.join("out.png");
        if let Some(bytes) = previous {
            std::fs::write(&out, bytes).unwrap();
        }
        let mut child = start(&d, "long.toml", "out.png");
        let_it_run(&mut child);
        signal(&child, "INT");
        let (status, took) = wait_at_most(&mut child, Duration::from_secs(5));
        let mut stderr = String::new();
        std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut stderr).unwrap();
        assert_eq!(status.code(), Some(130), "{status:?}: {stderr}");
        assert!(
            took < Duration::from_millis(1500),
            "SIGINT took {took:?} to stop the render"
        );
        assert!(stderr.contains("interrupted"), "{stderr}");
        match previous {
            Some(bytes) => assert_eq!(std::fs::read(&out).unwrap(), bytes),
            None => assert!(!out.exists(), "a cancelled render wrote {}", out.display()),
        }
        assert_eq!(temporaries(&d), Vec::<String>::new());
        std::fs::remove_dir_all(&d).unwrap();
    }
}

#[test]
fn sigkill_leaves_the_destination_absent_or_the_previous_file_intact() {
    for previous in [Some(PREVIOUS), None] {
        let d = temp_dir(if previous.is_some() {
            "kill-prev"
        } else {
            "kill-none"
        });
        let out = d.join("out.png");
        if let Some(bytes) = previous {
            std::fs::write(&out, bytes).unwrap();
        }
        let mut child = start(&d, "long.toml", "out.png");
        let_it_run(&mut child);
        signal(&child, "KILL");
        let (status, _) = wait_at_most(&mut child, Duration::from_secs(5));
        assert_eq!(
            status.code(),
            None,
            "SIGKILL gives no exit code: {status:?}"
        );
        match previous {
            Some(bytes) => assert_eq!(std::fs::read(&out).unwrap(), bytes),
            None => assert!(!out.exists(), "a killed render left {}", out.display()),
        }
        std::fs::remove_dir_all(&d).unwrap();
    }
}

#[test]
fn sigkill_at_any_moment_leaves_the_previous_file_or_a_whole_png() {
    // A render short enough to kill at many points of it, the PNG encoding and the write
    // included; a stale temporary from a kill is removed by the next write.
    let d = temp_dir("kill-any");
    std::fs::write(
        d.join("short.toml"),
        LONG.replace("width = 4000", "width = 1600")
            .replace("height = 4000", "height = 1200")
            .replace("samples = 6", "samples = 1"),
    )
    .unwrap();
    let out = d.join("out.png");
    let begin = Instant::now();
    let mut child = start(&d, "short.toml", "out.png");
    let (status, _) = wait_at_most(&mut child, Duration::from_secs(120));
    assert!(status.success());
    let whole = begin.elapsed();
    let complete = std::fs::read(&out).unwrap();
    let kills = 10;
    for k in 0..kills {
        std::fs::write(&out, PREVIOUS).unwrap();
        let mut child = start(&d, "short.toml", "out.png");
        // From a tenth of the run to a little past its end.
        std::thread::sleep(whole.mul_f64(0.1 + 1.1 * f64::from(k) / f64::from(kills)));
        signal(&child, "KILL");
        let _ = wait_at_most(&mut child, Duration::from_secs(5));
        let now = std::fs::read(&out).unwrap();
        assert!(
            now == PREVIOUS || now == complete,
            "kill {k}: the destination is neither the previous file nor the whole PNG \
             ({} bytes)",
            now.len()
        );
    }
    // A last, uninterrupted run clears what the kills left behind.
    let mut child = start(&d, "short.toml", "out.png");
    assert!(wait_at_most(&mut child, Duration::from_secs(120))
        .0
        .success());
    assert_eq!(std::fs::read(&out).unwrap(), complete);
    assert_eq!(temporaries(&d), Vec::<String>::new());
    std::fs::remove_dir_all(&d).unwrap();
}

/// Glass between two mirrors at the deepest depth the limits allow: every glass hit sends a
/// reflected and a refracted ray, and no ray leaves the hall, so the ray tree has 2^64
/// leaves. Even 4 × 4 pixels never finish — with `bailout = 0`, which traces every ray to
/// `max_depth` (the default 1/255 prunes the tree once a path's weight falls below it).
const HALL: &str = r#"
[image]
width = 4
height = 4
[camera]
eye = [0, 0, 0]
look_at = [1, 0.05, 0.02]
[shading]
max_depth = 64
bailout = 0
[[light]]
kind = "point"
position = [0, 3, 0]
[material.mirror]
kd = 0.1
kr = 0.9
[material.glass]
kd = 0
kr = 0.3
kt = 0.7
ior = 1.5
[[object]]
kind = "plane"
point = [5, 0, 0]
normal = [-1, 0, 0]
material = "mirror"
[[object]]
kind = "plane"
point = [-5, 0, 0]
normal = [1, 0, 0]
material = "mirror"
[[object]]
kind = "plane"
point = [2, 0, 0]
normal = [-1, 0, 0]
material = "glass"
[[object]]
kind = "plane"
point = [-2, 0, 0]
normal = [1, 0, 0]
material = "glass"
"#;

#[test]
fn issue_24_an_exponential_ray_tree_stops_within_a_second_of_sigterm_or_sigint() {
    let d = temp_dir("hall");
    std::fs::write(d.join("hall.toml"), HALL).unwrap();
    for (signal_name, code, backend) in [
        ("TERM", 143, "raytrace"),
        ("INT", 130, "raytrace"),
        ("TERM", 143, "raster"),
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_illum"))
            .args([
                "render",
                "hall.toml",
                "-q",
                "-o",
                "out.png",
                "--backend",
                backend,
            ])
            .current_dir(&d)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let_it_run(&mut child);
        signal(&child, signal_name);
        let (status, took) = wait_at_most(&mut child, Duration::from_secs(10));
        assert_eq!(status.code(), Some(code), "{signal_name} {backend}");
        assert!(
            took < Duration::from_secs(1),
            "{signal_name} took {took:?} to stop the {backend} render"
        );
        assert!(!d.join("out.png").exists());
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn issue_24_sigterm_while_loading_exits_at_once() {
    // A model that takes a while to read and build: 400,000 coincident triangles (every ray
    // through them meets all of them). Outside the render a signal ends the process at once.
    let d = temp_dir("coincident");
    let mut obj = String::from("v 0 0 0\nv 1 0 0\nv 0 1 0\n");
    obj.push_str(&"f 1 2 3\n".repeat(400_000));
    std::fs::write(d.join("stack.obj"), obj).unwrap();
    for delay in [50, 1500] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_illum"))
            .args([
                "render",
                "stack.obj",
                "-q",
                "--width",
                "64",
                "--height",
                "64",
            ])
            .current_dir(&d)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(delay));
        if child.try_wait().unwrap().is_some() {
            continue; // a fast machine: finished already
        }
        signal(&child, "TERM");
        let (status, took) = wait_at_most(&mut child, Duration::from_secs(10));
        assert_eq!(status.code(), Some(143), "after {delay} ms");
        assert!(took < Duration::from_secs(1), "after {delay} ms: {took:?}");
    }
    std::fs::remove_dir_all(&d).unwrap();
}
