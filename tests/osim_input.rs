//! OpenSim files as users hand them over, good and bad: motion files (.mot, .sto) and how their
//! columns find the model's coordinates; .osim files that cannot be read, each refused with one
//! message naming the file, the element or column, and the value; nothing half-written.

use std::path::{Path, PathBuf};
use std::process::Command;

use musclewrap::error::Error;
use musclewrap::model::{osim, Model};
use musclewrap::poses::{MotRows, RowReader};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn elements_text() -> String {
    std::fs::read_to_string(root().join("tests/data/opensim/elements.osim")).unwrap()
}

fn elements() -> Model {
    osim::load(&root().join("tests/data/opensim/elements.osim"), osim::Options::default()).unwrap().0
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("musclewrap-osim-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_musclewrap"))
}

/// Reads a motion file's text: its poses (one row per pose, model order) and notes.
fn mot(model: &Model, text: &str, renames: &[(&str, &str)]) -> Result<(Vec<Vec<f64>>, Vec<String>), Error> {
    let renames: Vec<(String, String)> = renames.iter().map(|(a, b)| (a.to_string(), b.to_string())).collect();
    let input = Box::new(std::io::Cursor::new(text.as_bytes().to_vec()));
    let (mut rows, notes) = MotRows::from_reader(model, "motion.mot", input, &renames)?;
    let mut out = Vec::new();
    rows.read(1000, &mut out)?;
    Ok((out.chunks(model.coordinates.len()).map(<[f64]>::to_vec).collect(), notes))
}

fn message(e: Error) -> String {
    e.to_string()
}

#[test]
fn motion_columns_find_coordinates_by_name_state_path_loose_name_and_rename() {
    let model = elements();
    let c = |n: &str| model.coordinate(n).unwrap();
    let text = "a motion\nversion=1\ninDegrees=yes\nendheader\n\
                time\tb_rot\t/jointset/pin/pin_q/value\tSLIDERQ\tweird\textra\n\
                0.0\t90\t-45\t0.02\t30\t7\n0.1\t180\t0\t-0.01\t-60\t8\n";
    let (poses, notes) = mot(&model, text, &[("weird", "uni_x")]).unwrap();
    assert_eq!(poses.len(), 2);
    let rad = std::f64::consts::PI / 180.0;
    assert_eq!(poses[0][c("b_rot")], 90.0 * rad);
    assert_eq!(poses[0][c("pin_q")], -45.0 * rad);
    assert_eq!(poses[0][c("slider_q")], 0.02, "a translation is not converted");
    assert_eq!(poses[1][c("uni_x")], -60.0 * rad);
    assert_eq!(poses[1][c("ball_x")], model.coordinates[c("ball_x")].default, "others at their defaults");
    assert_eq!(notes.len(), 1, "{notes:?}");
    assert!(notes[0].contains("extra") && !notes[0].contains("time"), "{notes:?}");
}

#[test]
fn motion_angles_follow_in_degrees() {
    let model = elements();
    let b = model.coordinate("b_rot").unwrap();
    let (radians, notes) = mot(&model, "inDegrees=no\nendheader\ntime b_rot\n0 0.5\n", &[]).unwrap();
    assert_eq!((radians[0][b], notes.len()), (0.5, 0));
    // DAS3's own files have no inDegrees (their header is older): degrees, with a warning.
    let (degrees, notes) = mot(&model, "nRows=1\nendheader\ntime b_rot\n0 90\n", &[]).unwrap();
    assert_eq!(degrees[0][b], std::f64::consts::FRAC_PI_2);
    assert!(notes.iter().any(|n| n.starts_with("warning:") && n.contains("inDegrees")), "{notes:?}");
    let e = message(mot(&model, "inDegrees=maybe\nendheader\ntime b_rot\n0 1\n", &[]).unwrap_err());
    assert!(e.contains("inDegrees=maybe"), "{e}");
}

#[test]
fn bad_motion_files_name_the_file_row_and_column() {
    let model = elements();
    let e = message(mot(&model, "inDegrees=yes\nendheader\ntime hip knee\n0 1 2\n", &[]).unwrap_err());
    assert!(e.contains("motion.mot") && e.contains("no column names a coordinate") && e.contains("hip knee"), "{e}");
    let e = message(mot(&model, "inDegrees=yes\nendheader\ntime b_rot pin_q\n0 1 2\n0.1 NaN 2\n", &[]).unwrap_err());
    assert!(e.contains("line 5") && e.contains("\"b_rot\"") && e.contains("NaN"), "{e}");
    let e = message(mot(&model, "inDegrees=yes\nendheader\ntime b_rot\n0 1 2\n", &[]).unwrap_err());
    assert!(e.contains("line 4") && e.contains("3 values for 2 columns"), "{e}");
    let e = message(mot(&model, "inDegrees=yes\ntime b_rot\n0 1\n", &[]).unwrap_err());
    assert!(e.contains("endheader"), "{e}");
    let e = message(mot(&model, "endheader\ntime b_rot B_ROT\n0 1 2\n", &[]).unwrap_err());
    assert!(e.contains("both give the coordinate b_rot"), "{e}");
}

/// The error an .osim text gives, as the user reads it.
fn osim_error(text: &str) -> String {
    message(osim::read_str(text, "model.osim", osim::Options::default()).unwrap_err())
}

#[test]
fn malformed_xml_names_the_line_and_column() {
    let e = osim_error("<OpenSimDocument Version=\"40000\">\n<Model name=\"m\">\n  <BodySet>\n</Model>\n");
    assert!(e.starts_with("model.osim:4:1: XML:") && e.contains("BodySet"), "{e}");
    let e = osim_error("<Model name=\"m\"/>");
    assert!(e.contains("not an OpenSim model"), "{e}");
    let e = osim_error("<OpenSimDocument Version=\"20302\"><Model/></OpenSimDocument>");
    assert!(e.contains("Version 20302"), "{e}");
}

#[test]
fn a_socket_naming_a_missing_frame_is_refused_with_its_element_and_value() {
    let text = elements_text().replacen(
        "<socket_parent_frame>/bodyset/b</socket_parent_frame>",
        "<socket_parent_frame>/bodyset/nowhere</socket_parent_frame>",
        1,
    );
    let e = osim_error(&text);
    assert!(e.starts_with("model.osim:") && e.contains("/bodyset/nowhere") && e.contains("PathPoint"), "{e}");
}

#[test]
fn a_wrap_object_no_body_has_is_refused() {
    let text = elements_text().replacen("<wrap_object>cyl_all</wrap_object>", "<wrap_object>cyl_none</wrap_object>", 1);
    let e = osim_error(&text);
    assert!(e.contains("PathWrap") && e.contains("\"cyl_none\"") && e.contains("no body has"), "{e}");
}

#[test]
fn an_unsupported_wrap_object_is_refused_unless_skipped() {
    let torus = "<WrapTorus name=\"knee_torus\"><active>true</active><inner_radius>0.01</inner_radius><outer_radius>0.05</outer_radius></WrapTorus>";
    let text =
        elements_text().replacen("<WrapObjectSet><objects>", &format!("<WrapObjectSet><objects>{torus}"), 1).replacen(
            "<PathWrapSet><objects>",
            "<PathWrapSet><objects><PathWrap name=\"pw_torus\"><wrap_object>knee_torus</wrap_object></PathWrap>",
            1,
        );
    let e = osim_error(&text);
    assert!(e.contains("WrapTorus") && e.contains("knee_torus") && e.contains("--skip-unsupported"), "{e}");
    let line: u32 = e.split(':').nth(1).unwrap().parse().unwrap();
    assert!(text.lines().nth(line as usize - 1).unwrap().contains("knee_torus"), "the line is the element's");
    let import = osim::read_str(&text, "model.osim", osim::Options { skip_unsupported: true }).unwrap();
    assert!(import.notes.iter().any(|n| n.contains("knee_torus") && n.contains("left out")), "{:?}", import.notes);
}

#[test]
fn a_missing_file_is_named() {
    let e = message(osim::load(Path::new("/nonexistent/model.osim"), osim::Options::default()).unwrap_err());
    assert!(e.contains("/nonexistent/model.osim"), "{e}");
}

/// `musclewrap import` of a bad file writes no TOML; a sweep whose motion file is bad, or
/// (with --strict) leaves a coordinate's range, leaves the previous run's files as they were.
#[test]
fn bad_files_leave_nothing_half_written() {
    let dir = temp("bad");
    let bad = dir.join("bad.osim");
    std::fs::write(
        &bad,
        elements_text().replacen("<wrap_object>cyl_all</wrap_object>", "<wrap_object>x</wrap_object>", 1),
    )
    .unwrap();
    let toml = dir.join("bad.toml");
    let o = bin().args(["import", bad.to_str().unwrap(), "--out", toml.to_str().unwrap()]).output().unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("\"x\""));
    assert!(!toml.exists());

    let model = root().join("tests/data/opensim/elements.osim");
    let out = dir.join("run");
    let sweep = |poses: &Path, extra: &[&str]| {
        let mut c = bin();
        c.args(["sweep", model.to_str().unwrap(), "--poses", poses.to_str().unwrap(), "--device", "cpu", "--quiet"])
            .args(["--no-plots", "--out", out.to_str().unwrap()])
            .args(extra);
        c.output().unwrap()
    };
    let good = dir.join("good.mot");
    std::fs::write(&good, "inDegrees=yes\nendheader\ntime b_rot pin_q\n0 10 20\n0.1 20 30\n").unwrap();
    let o = sweep(&good, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let before = std::fs::read(out.join("lengths.npy")).unwrap();
    let files = std::fs::read_dir(&out).unwrap().count();

    let nan = dir.join("nan.mot");
    std::fs::write(&nan, "inDegrees=yes\nendheader\ntime b_rot pin_q\n0 10 20\n0.1 nan 30\n").unwrap();
    let far = dir.join("far.mot");
    std::fs::write(&far, "inDegrees=yes\nendheader\ntime b_rot pin_q\n0 10 20\n0.1 100 30\n").unwrap();
    for (poses, extra, says) in
        [(&nan, &[][..], "\"b_rot\""), (&far, &["--strict"][..], "b_rot goes from 10.000 to 100.000")]
    {
        let o = sweep(poses, extra);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(says), "{err}");
        assert_eq!(std::fs::read(out.join("lengths.npy")).unwrap(), before, "{}", poses.display());
        assert_eq!(std::fs::read_dir(&out).unwrap().count(), files);
    }
    // Without --strict, a warning naming the coordinate, how many poses and its range.
    let o = sweep(&far, &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success() && err.contains("warning:") && err.contains("(1 of 2 poses), outside its range"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
