//! `nyquist batch`: mixed inputs, resume, overwrite, dry runs, refusals,
//! and kills mid-run that lose nothing.

use crate::common;

use std::collections::BTreeMap;
use std::hash::{Hash, Hasher};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn nyquist(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_nyquist")).args(args).output().expect("run nyquist")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Every file under `dir` with a hash of its bytes.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, u64> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().filter_map(|e| e.ok()) {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let mut h = std::collections::hash_map::DefaultHasher::new();
                std::fs::read(&p).unwrap().hash(&mut h);
                out.insert(p.strip_prefix(dir).unwrap().to_path_buf(), h.finish());
            }
        }
    }
    out
}

/// A tree with good, corrupt, empty, unsupported, truncated and nested files.
fn mixed_tree(root: &Path) {
    let a = |n: &str| common::asset(n);
    std::fs::create_dir_all(root.join("sub/deeper")).unwrap();
    std::fs::copy(a("astronaut.png"), root.join("astronaut.png")).unwrap();
    std::fs::copy(a("camera.png"), root.join("sub/camera.png")).unwrap();
    std::fs::copy(a("horse.png"), root.join("sub/deeper/horse.png")).unwrap();
    std::fs::copy(a("retina.jpg"), root.join("sub/retina.jpg")).unwrap();
    std::fs::write(root.join("corrupt.png"), b"\x89PNG\r\n\x1a\nnot really").unwrap();
    std::fs::write(root.join("empty.png"), b"").unwrap();
    std::fs::write(root.join("notes.txt"), b"not an image").unwrap();
    // A valid 1x1 BMP.
    let mut bmp = b"BM".to_vec();
    bmp.extend(58u32.to_le_bytes());
    bmp.extend([0, 0, 0, 0]);
    bmp.extend(54u32.to_le_bytes());
    bmp.extend(40u32.to_le_bytes());
    bmp.extend(1i32.to_le_bytes());
    bmp.extend(1i32.to_le_bytes());
    bmp.extend(1u16.to_le_bytes());
    bmp.extend(24u16.to_le_bytes());
    bmp.extend([0u8; 24]);
    bmp.extend([0, 0, 255, 0]);
    std::fs::write(root.join("sub/pixel.bmp"), bmp).unwrap();
    let bytes = std::fs::read(a("chelsea.png")).unwrap();
    std::fs::write(root.join("sub/truncated.png"), &bytes[..bytes.len() / 3]).unwrap();
}

fn log_lines(p: &Path) -> Vec<String> {
    std::fs::read_to_string(p).unwrap().lines().map(String::from).collect()
}

#[test]
fn a_mixed_tree_gives_the_right_outputs_errors_and_exit_code_and_leaves_inputs_alone() {
    let d = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let (input, out, log) = (d.path().join("in"), d.path().join("out"), d.path().join("log.jsonl"));
    mixed_tree(&input);
    let before = snapshot(&input);
    let o = nyquist(&["batch", s(&input), "-o", s(&out), "--width", "64", "--log", s(&log)]);
    assert_eq!(o.status.code(), Some(1), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(snapshot(&input), before, "inputs must be byte-identical afterwards");
    let outputs: Vec<PathBuf> =
        snapshot(&out).into_keys().filter(|p| !p.starts_with(".nyquist-manifest.tsv")).collect();
    let want: Vec<PathBuf> =
        ["astronaut.png", "sub/camera.png", "sub/deeper/horse.png", "sub/retina.jpg", "sub/pixel.bmp"]
            .iter()
            .map(PathBuf::from)
            .collect();
    let mut got = outputs.clone();
    got.sort();
    let mut want_sorted = want.clone();
    want_sorted.sort();
    assert_eq!(got, want_sorted);
    for p in &want {
        let img = image::open(out.join(p)).unwrap();
        assert_eq!(img.width(), 64, "{}", p.display());
    }
    // Layouts kept: camera is grey, horse RGBA.
    assert_eq!(image::open(out.join("sub/camera.png")).unwrap().color(), image::ColorType::L8);
    assert_eq!(image::open(out.join("sub/deeper/horse.png")).unwrap().color(), image::ColorType::Rgba8);
    let lines = log_lines(&log);
    assert_eq!(lines.len(), 9, "one log line per file: {lines:#?}");
    for (name, status, reason) in [
        ("corrupt.png", "failed", "cannot decode"),
        ("empty.png", "failed", "empty file"),
        ("notes.txt", "skipped", "not an image"),
        ("pixel.bmp", "done", "\"reason\":\"\""),
        ("truncated.png", "failed", "cannot decode"),
        ("astronaut.png", "done", "\"reason\":\"\""),
    ] {
        let l = lines
            .iter()
            .find(|l| l.contains(&format!("{name}\",\"output")))
            .unwrap_or_else(|| panic!("{name} not logged"));
        assert!(l.contains(&format!("\"status\":\"{status}\"")) && l.contains(reason), "{l}");
    }
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("5 done, 0 skipped, 3 failed, 1 non-image file skipped"), "{err}");
    // --strict: the text file fails too.
    let o = nyquist(&["batch", s(&input), "-o", s(&d.path().join("strict")), "--width", "64", "--strict"]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("5 done, 0 skipped, 4 failed") && err.contains("notes.txt: not an image"), "{err}");
}

#[test]
fn a_folder_with_only_other_files_beside_the_images_succeeds() {
    let d = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let (input, out) = (d.path().join("in"), d.path().join("out"));
    std::fs::create_dir_all(&input).unwrap();
    std::fs::copy(common::asset("coffee.png"), input.join("a.png")).unwrap();
    for name in ["notes.txt", "notes.md", "README"] {
        std::fs::write(input.join(name), b"words").unwrap();
    }
    // Same stems as each other: with --format tiff they would have
    // collided if they were taken as images.
    let o = nyquist(&["batch", s(&input), "-o", s(&out), "--width", "50", "--format", "tiff"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("1 done, 0 skipped, 0 failed, 3 non-image files skipped"), "{err}");
    assert!(out.join("a.tif").is_file());
}

/// The stage times, parsed from the summary: name -> seconds.
fn stage_times(err: &str) -> BTreeMap<String, f64> {
    let line = err.lines().find(|l| l.starts_with("time by stage")).unwrap_or_else(|| panic!("no stage line: {err}"));
    let list = line.split_once(": ").unwrap().1.split(';').next().unwrap();
    list.split(", ")
        .map(|p| {
            let (name, secs) = p.rsplit_once(' ').unwrap();
            (name.to_string(), secs.parse().unwrap())
        })
        .collect()
}

#[test]
fn a_batch_says_where_its_time_went_by_stage() {
    let d = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let input = d.path().join("in");
    std::fs::create_dir_all(&input).unwrap();
    for (i, name) in ["coffee.png", "chelsea.png", "retina.jpg"].iter().enumerate() {
        let ext = name.rsplit_once('.').unwrap().1;
        std::fs::copy(common::asset(name), input.join(format!("{i}.{ext}"))).unwrap();
    }
    let out = d.path().join("gpu");
    let o = nyquist(&["batch", s(&input), "-o", s(&out), "--width", "64", "--format", "jpg"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let t = stage_times(&err);
    for stage in ["decode", "upload", "setup", "GPU", "readback", "encode"] {
        assert!(t.contains_key(stage), "{stage} missing: {err}");
    }
    assert!(t["decode"] > 0.0 && t["GPU"] > 0.0, "{err}");
    let out = d.path().join("cpu");
    let o = nyquist(&["batch", s(&input), "-o", s(&out), "--width", "64", "--backend", "cpu"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let t = stage_times(&err);
    assert!(t.contains_key("decode") && t.contains_key("resample (host)"), "{err}");
    assert!(!t.contains_key("GPU") && !t.contains_key("upload"), "the CPU engine has no GPU stages: {err}");
}

#[test]
fn reruns_resume_overwrite_redoes_and_dry_run_writes_nothing() {
    let d = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let (input, out, log) = (d.path().join("in"), d.path().join("out"), d.path().join("log.jsonl"));
    std::fs::create_dir_all(&input).unwrap();
    for i in 0..4 {
        std::fs::copy(common::asset("coffee.png"), input.join(format!("c{i}.png"))).unwrap();
    }
    let run = |extra: &[&str]| {
        let mut a = vec!["batch", s(&input), "-o", s(&out), "--width", "50", "--log", s(&log)];
        a.extend(extra);
        nyquist(&a)
    };
    assert!(run(&[]).status.success());
    let first = snapshot(&out);
    let mtime = |p: &str| std::fs::metadata(out.join(p)).unwrap().modified().unwrap();
    let t0 = mtime("c0.png");
    std::thread::sleep(Duration::from_millis(20));
    // Resume: everything is complete.
    let o = run(&[]);
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("0 done, 4 skipped, 0 failed"));
    assert_eq!(mtime("c0.png"), t0, "a complete output is not rewritten");
    // Dry run: nothing is written, not even the manifest or the log, and a
    // missing OUTDIR is not created.
    let log_before = log_lines(&log).len();
    let o = nyquist(&["batch", s(&input), "-o", s(&out), "--width", "51", "--dry-run", "--log", s(&log)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(snapshot(&out), first);
    assert_eq!(log_lines(&log).len(), log_before);
    assert!(String::from_utf8_lossy(&o.stdout).contains("would write"));
    let fresh = d.path().join("fresh");
    let o =
        nyquist(&["batch", s(&input), "-o", s(&fresh), "--width", "51", "--dry-run", "--log", s(&d.path().join("l2"))]);
    assert!(o.status.success());
    assert!(!fresh.exists() && !d.path().join("l2").exists(), "a dry run creates nothing");
    // Overwrite redoes them.
    let o = run(&["--overwrite"]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("4 done, 0 skipped"), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(mtime("c0.png") > t0);
    // Other options redo them too (and change the result).
    let o = nyquist(&["batch", s(&input), "-o", s(&out), "--width", "40"]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("4 done, 0 skipped"));
    assert_eq!(image::open(out.join("c1.png")).unwrap().width(), 40);
    // A changed input is redone as well.
    std::thread::sleep(Duration::from_millis(20));
    std::fs::copy(common::asset("chelsea.png"), input.join("c2.png")).unwrap();
    let o = nyquist(&["batch", s(&input), "-o", s(&out), "--width", "40"]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("1 done, 3 skipped"), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn collisions_and_overwriting_inputs_are_refused_before_any_work() {
    let d = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let (input, out) = (d.path().join("in"), d.path().join("out"));
    std::fs::create_dir_all(&input).unwrap();
    std::fs::copy(common::asset("coffee.png"), input.join("a.png")).unwrap();
    std::fs::copy(common::asset("retina.jpg"), input.join("a.jpg")).unwrap();
    let o = nyquist(&["batch", s(&input), "-o", s(&out), "--width", "50", "--format", "png"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("would both write"));
    assert!(!out.exists(), "nothing may be written");
    let o = nyquist(&["batch", s(&input), "-o", s(&input), "--width", "50"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("is an input"));
    let o = nyquist(&["batch", s(&d.path().join("nope")), "-o", s(&out), "--width", "50"]);
    assert_eq!(o.status.code(), Some(2));
    let o = nyquist(&["batch", &format!("{}/*.webp", s(&input)), "-o", s(&out), "--width", "50"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("matches no file"));
}

#[test]
fn globs_keep_paths_below_their_fixed_prefix() {
    let d = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let (input, out) = (d.path().join("in"), d.path().join("out"));
    mixed_tree(&input);
    let pattern = format!("{}/**/*.png", s(&input));
    let o = nyquist(&["batch", &pattern, "-o", s(&out), "--width", "32", "--format", "exr"]);
    assert_eq!(o.status.code(), Some(1)); // corrupt, empty and truncated PNGs fail
    assert!(out.join("sub/deeper/horse.exr").is_file());
    assert!(out.join("astronaut.exr").is_file());
    assert!(!out.join("sub/retina.exr").exists(), "the glob takes only .png");
}

fn many_inputs(dir: &Path, n: usize) {
    std::fs::create_dir_all(dir).unwrap();
    for i in 0..n {
        std::fs::copy(common::asset("astronaut.png"), dir.join(format!("img{i:03}.png"))).unwrap();
    }
}

/// Starts a batch and waits until it has finished at least one output.
fn start_and_wait(input: &Path, out: &Path) -> std::process::Child {
    let child = Command::new(env!("CARGO_BIN_EXE_nyquist"))
        .args(["batch", s(input), "-o", s(out), "--width", "300", "--backend", "cpu", "--jobs", "1"])
        .stderr(Stdio::null())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let t = Instant::now();
    while t.elapsed() < Duration::from_secs(60) {
        // Completed outputs: lines that are not invalidations.
        let n = std::fs::read_to_string(out.join(".nyquist-manifest.tsv"))
            .map(|m| m.lines().filter(|l| !l.starts_with("-\t")).count())
            .unwrap_or(0);
        if n >= 2 {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    child
}

#[test]
fn a_run_killed_mid_way_loses_nothing_and_a_rerun_completes_it() {
    let d = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let (input, out, clean) = (d.path().join("in"), d.path().join("out"), d.path().join("clean"));
    many_inputs(&input, 40);
    let mut child = start_and_wait(&input, &out);
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    // Whatever is there under its final name is complete and decodes.
    let after_kill = snapshot(&out);
    assert!(after_kill.len() < 41, "the kill came too late to test anything");
    for p in after_kill.keys() {
        let name = p.to_string_lossy();
        if name.ends_with(".png") && !name.contains(".nyquist-tmp-") {
            image::open(out.join(p)).unwrap_or_else(|e| panic!("{name} is corrupt after a kill: {e}"));
        }
    }
    // The rerun removes temporaries, skips what was complete, does the rest,
    // and matches a clean run.
    let completed = std::fs::read_to_string(out.join(".nyquist-manifest.tsv"))
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with("-\t"))
        .count();
    let o = nyquist(&["batch", s(&input), "-o", s(&out), "--width", "300", "--backend", "cpu"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        completed >= 2 && err.contains(&format!("{completed} skipped")),
        "the rerun resumes: {completed} complete before; {err}"
    );
    let o = nyquist(&["batch", s(&input), "-o", s(&clean), "--width", "300", "--backend", "cpu"]);
    assert!(o.status.success());
    let (a, b) = (snapshot(&out), snapshot(&clean));
    let files = |m: &BTreeMap<PathBuf, u64>| -> BTreeMap<PathBuf, u64> {
        m.iter().filter(|(p, _)| p.extension().is_some_and(|e| e == "png")).map(|(p, h)| (p.clone(), *h)).collect()
    };
    assert!(a.keys().all(|p| !p.to_string_lossy().contains(".nyquist-tmp-")), "temporaries were left: {a:?}");
    assert_eq!(files(&a), files(&b), "every output must match a clean run");
    assert_eq!(files(&a).len(), 40);
}

#[test]
fn sigint_finishes_the_files_in_flight_and_starts_no_more() {
    interrupted_by("-INT");
}

#[test]
fn sigterm_finishes_the_files_in_flight_and_starts_no_more() {
    interrupted_by("-TERM");
}

fn interrupted_by(signal: &str) {
    let d = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let (input, out) = (d.path().join("in"), d.path().join("out"));
    many_inputs(&input, 40);
    let child = start_and_wait(&input, &out);
    let ok = Command::new("kill").args([signal, &child.id().to_string()]).status().unwrap();
    assert!(ok.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "interrupted runs exit 130");
    let after = snapshot(&out);
    assert!(after.keys().all(|p| !p.to_string_lossy().contains(".nyquist-tmp-")), "partial output left: {after:?}");
    let done = after.keys().filter(|p| p.extension().is_some_and(|e| e == "png")).count();
    assert!(done < 40, "it should have stopped early ({done} done)");
    let manifest = std::fs::read_to_string(out.join(".nyquist-manifest.tsv")).unwrap();
    let recorded = manifest.lines().filter(|l| !l.starts_with("-\t")).count();
    assert_eq!(recorded, done, "every finished output is recorded, and only those");
}

#[test]
fn files_a_batch_did_not_write_are_never_replaced_without_overwrite() {
    let d = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let (input, out) = (d.path().join("in"), d.path().join("out"));
    std::fs::create_dir_all(&input).unwrap();
    std::fs::create_dir_all(&out).unwrap();
    std::fs::copy(common::asset("coffee.png"), input.join("a.png")).unwrap();
    std::fs::copy(common::asset("camera.png"), out.join("a.png")).unwrap();
    let before = std::fs::read(out.join("a.png")).unwrap();
    let o = nyquist(&["batch", s(&input), "-o", s(&out), "--width", "50"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not written by nyquist batch"));
    assert_eq!(std::fs::read(out.join("a.png")).unwrap(), before, "a foreign file was replaced");
    let o = nyquist(&["batch", s(&input), "-o", s(&out), "--width", "50", "--overwrite"]);
    assert!(o.status.success());
    assert_eq!(image::open(out.join("a.png")).unwrap().width(), 50);
}

#[test]
fn symbolic_links_cannot_turn_an_output_into_an_input() {
    let d = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let (tree, out) = (d.path().join("tree"), d.path().join("out"));
    std::fs::create_dir_all(tree.join("sub")).unwrap();
    std::fs::create_dir_all(&out).unwrap();
    std::fs::copy(common::asset("coffee.png"), tree.join("sub/a.png")).unwrap();
    std::os::unix::fs::symlink(tree.join("sub"), out.join("sub")).unwrap();
    let before = snapshot(&tree);
    let o = nyquist(&["batch", s(&tree), "-o", s(&out), "--width", "50", "--overwrite"]);
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("is an input"));
    assert_eq!(snapshot(&tree), before);
    // A link loop inside an input tree is not followed.
    std::fs::remove_file(out.join("sub")).unwrap();
    std::os::unix::fs::symlink(&tree, tree.join("sub/loop")).unwrap();
    let o = nyquist(&["batch", s(&tree), "-o", s(&out), "--width", "50"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(snapshot(&out).keys().filter(|p| p.extension().is_some_and(|e| e == "png")).count(), 1);
}

#[test]
fn one_file_reached_twice_or_spelled_twice_is_done_once() {
    let d = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let (input, out) = (d.path().join("in"), d.path().join("out"));
    std::fs::create_dir_all(input.join("sub")).unwrap();
    std::fs::copy(common::asset("coffee.png"), input.join("sub/a.png")).unwrap();
    let glob = format!("{}/./**/*.png", s(&input));
    let o = nyquist(&["batch", s(&input), &glob, "-o", s(&out), "--width", "50"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("sub/a.png").is_file());
    assert!(String::from_utf8_lossy(&o.stderr).contains("1 done"));
}

#[test]
fn an_outdir_inside_a_glob_tree_is_left_out_on_reruns() {
    let d = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let p = d.path().join("p");
    std::fs::create_dir_all(&p).unwrap();
    std::fs::copy(common::asset("coffee.png"), p.join("a.png")).unwrap();
    let (glob, out) = (format!("{}/**/*.png", s(&p)), p.join("thumbs"));
    for _ in 0..2 {
        let o = nyquist(&["batch", &glob, "-o", s(&out), "--width", "50"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    assert!(!out.join("thumbs").exists());
}

#[test]
fn a_second_batch_into_the_same_outdir_is_refused_and_stale_locks_are_taken_over() {
    let d = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let (input, out) = (d.path().join("in"), d.path().join("out"));
    std::fs::create_dir_all(&input).unwrap();
    std::fs::create_dir_all(&out).unwrap();
    std::fs::copy(common::asset("coffee.png"), input.join("a.png")).unwrap();
    // A live process holds it (this test).
    std::fs::write(out.join(".nyquist-lock"), std::process::id().to_string()).unwrap();
    let o = nyquist(&["batch", s(&input), "-o", s(&out), "--width", "50"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("another nyquist batch"));
    // A dead one did: the lock is stale.
    std::fs::write(out.join(".nyquist-lock"), "4000000").unwrap();
    let o = nyquist(&["batch", s(&input), "-o", s(&out), "--width", "50"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!out.join(".nyquist-lock").exists(), "the lock is released");
}
