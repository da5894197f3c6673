//! DCM 2.0 calibration files (`epas_tuner::calibration`, `epas-tuner dcm`): export → import
//! round trips (a table BST bit for bit, a power-law BST within 1 % of J), a hand-written
//! file with the layout quirks of real ones (`tests/data/hand_written.dcm`), and the real
//! binary's exit code 2 with file and line for broken files.

use std::ffi::OsStr;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Output;

use epas_tuner::calibration::{
    BlockKind, CalibrationError, Values, export_setup, import_into, parse_dcm, write_dcm,
};
use epas_tuner::evaluation::{EvalOptions, evaluate};
use epas_tuner::setup::load::{default_setup, load_setup, parse_setup};
use epas_tuner::setup::{BstForm, Setup};

const HAND_WRITTEN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/hand_written.dcm");

#[path = "common/bin.rs"]
mod bin;
use bin::{TempDir, assert_bad_input, assert_ok, epas};

/// The default car with its BST switched to the tables it carries, and gains whose decimal
/// forms are long, so a lossy number format would show.
fn table_car() -> Setup {
    let mut s = default_setup().expect("the default preset loads");
    s.ecu.bst.form = BstForm::Table;
    s.ecu.bst.gain = 0.1 + 0.2;
    s.ecu.active_return.gain = 1.0 / 3.0;
    s.ecu.active_damping.damping_nms_per_rad[1] = std::f64::consts::PI / 10.0;
    s.ecu.friction_compensation.gain = 0.7 * 1.1;
    s.ecu.inertia_compensation.inertia_kgm2 = vec![0.06, 1e-7 * 3.0];
    s.ecu.bst.curves[3].assist_nm[5] = 8.112582615193869;
    s
}

fn round_trip(setup: &Setup) -> Setup {
    let text = write_dcm(&export_setup(setup).expect("exports"));
    let file = parse_dcm(text.as_bytes(), "rt.dcm").expect("parses its own output");
    let import = import_into(setup, &file, "rt.dcm").expect("imports its own output");
    assert_eq!(import.applied.len(), 10, "{:?}", import.applied);
    assert!(import.unknown.is_empty() && import.notes.is_empty());
    import.setup
}

#[test]
fn a_table_bst_and_every_curve_and_gain_round_trip_bit_for_bit() {
    let original = table_car();
    let back = round_trip(&original);
    // The whole setup: BST tables, curves, gains, and everything the file does not touch.
    assert_eq!(back, original);
    for (a, b) in back.ecu.bst.curves.iter().zip(&original.ecu.bst.curves) {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(&a.torsion_bar_torque_nm),
            bits(&b.torsion_bar_torque_nm)
        );
        assert_eq!(bits(&a.assist_nm), bits(&b.assist_nm));
    }
    assert_eq!(back.ecu.bst.gain.to_bits(), (0.1f64 + 0.2).to_bits());
}

#[test]
fn custom_names_are_written_and_read_back() {
    let mut original = table_car();
    original.calibration.bst_map = "Veh.Steer.Assist[0]".into();
    original.calibration.damping_function = "OEM_Damp".into();
    let text = write_dcm(&export_setup(&original).unwrap());
    assert!(
        text.contains("KENNFELD Veh.Steer.Assist[0] 12 7\n"),
        "{text}"
    );
    assert!(text.contains("   FKT OEM_Damp \"\""), "{text}");
    assert_eq!(round_trip(&original), original);
    // The default names do not know the renamed map: it is reported, the rest applies.
    let file = parse_dcm(text.as_bytes(), "c.dcm").unwrap();
    let import = import_into(&table_car(), &file, "c.dcm").unwrap();
    assert_eq!(import.applied.len(), 9);
    assert_eq!(import.unknown.len(), 1);
    assert_eq!(import.unknown[0].name, "Veh.Steer.Assist[0]");
    assert_eq!(import.unknown[0].kind, BlockKind::Kennfeld);
}

#[test]
fn a_power_law_bst_round_trips_as_a_table_within_one_percent_of_j() {
    let original = default_setup().unwrap();
    assert_eq!(original.ecu.bst.form, BstForm::PowerLaw);
    let back = round_trip(&original);
    assert_eq!(back.ecu.bst.form, BstForm::Table);
    // The curves keep their speeds and power-law numbers, so the form can be switched back.
    for (a, b) in back.ecu.bst.curves.iter().zip(&original.ecu.bst.curves) {
        assert_eq!((a.speed_kph, a.a, a.b), (b.speed_kph, b.a, b.b));
        assert_eq!(a.torsion_bar_torque_nm.len(), 25);
    }
    let mut switched_back = back.clone();
    switched_back.ecu.bst.form = BstForm::PowerLaw;
    assert!(epas_tuner::setup::validate::validate(&switched_back).is_ok());
    // Apart from the BST, nothing changed.
    let mut same = back.clone();
    same.ecu.bst = original.ecu.bst.clone();
    assert_eq!(same, original);

    let cost = |s: &Setup| {
        evaluate(s, &EvalOptions::default(), &|_| {})
            .expect("evaluates")
            .cost
            .expect("a cost")
    };
    let (j0, j1) = (cost(&original), cost(&back));
    let relative = (j1 - j0) / j0;
    println!(
        "power-law round trip: J {j0:.6} -> {j1:.6} ({:+.3} %)",
        100.0 * relative
    );
    assert!(relative.abs() < 0.01, "J {j0} -> {j1}");
}

#[test]
fn the_hand_written_file_applies_its_known_characteristics() {
    let bytes = fs::read(HAND_WRITTEN).unwrap();
    // The fixture keeps the quirks it exists for (see tests/data/.gitattributes).
    assert!(bytes.windows(2).any(|w| w == b"\r\n"), "CRLF");
    assert!(bytes.contains(&0xB0), "a Latin-1 degree sign");
    assert!(std::str::from_utf8(&bytes).is_err(), "not UTF-8");

    let base = default_setup().unwrap();
    let file = parse_dcm(&bytes, "hand_written.dcm").expect("parses");
    let import = import_into(&base, &file, "hand_written.dcm").expect("applies");
    let s = &import.setup;

    let applied: Vec<(&str, usize)> = import
        .applied
        .iter()
        .map(|a| (a.name.as_str(), a.line))
        .collect();
    assert_eq!(
        applied,
        [
            ("EPAS_Bst_Gain_C", 16),
            ("EPAS_Bst_MAP", 24),
            ("EPAS_ActRet_CUR", 44),
            ("EPAS_ActRet_Gain_C", 56),
            ("EPAS_ActDamp_CUR", 61),
            ("EPAS_FricComp_CUR", 69),
            ("EPAS_InertComp_CUR", 76)
        ]
    );
    let unknown: Vec<(&str, BlockKind)> = import
        .unknown
        .iter()
        .map(|u| (u.name.as_str(), u.kind))
        .collect();
    assert_eq!(
        unknown,
        [
            ("OEM_Mode_C", BlockKind::Festwert),
            ("OEM_Other_CUR", BlockKind::Kennlinie)
        ]
    );
    let notes: Vec<usize> = import.notes.iter().map(|n| n.line).collect();
    assert_eq!(notes, [8, 49, 92, 96, 100], "{:?}", import.notes);
    assert!(
        import.notes[2]
            .text
            .contains("FESTWERTEBLOCK OEM_Block skipped")
    );
    assert!(import.notes[1].text.contains("VAR Markt=EU"));

    // The BST map became a table at the file's three speeds; 0, 60 and 140 km/h are curves of
    // the default car too, so they keep its power-law numbers.
    assert_eq!(s.ecu.bst.form, BstForm::Table);
    assert_eq!(s.ecu.bst.gain, 0.95);
    let speeds: Vec<f64> = s.ecu.bst.curves.iter().map(|c| c.speed_kph).collect();
    assert_eq!(speeds, [0.0, 60.0, 140.0]);
    let swt = [0.0, 0.5, 1.0, 2.0, 4.0, 8.0];
    let rows = [
        [0.0, 0.4, 2.5, 16.0, 110.0, 850.0],
        [0.0, 0.1, 0.6, 4.5, 32.0, 240.0],
        [0.0, 0.05, 0.3, 2.0, 15.0, 115.0],
    ];
    for (c, row) in s.ecu.bst.curves.iter().zip(rows) {
        assert_eq!(c.torsion_bar_torque_nm, swt);
        assert_eq!(c.assist_nm, row);
        let old = base
            .ecu
            .bst
            .curves
            .iter()
            .find(|o| o.speed_kph == c.speed_kph)
            .unwrap();
        assert_eq!((c.a, c.b), (old.a, old.b));
    }
    let r = &s.ecu.active_return;
    assert_eq!(r.speeds_kph, [0.0, 20.0, 80.0, 160.0]);
    assert_eq!(r.stiffness_nm_per_deg, [0.0, 0.025, 0.01, 0.0]);
    assert_eq!(r.gain, 1.2);
    let d = &s.ecu.active_damping;
    assert_eq!(d.speeds_kph, [0.0, 60.0, 150.0]);
    assert_eq!(d.damping_nms_per_rad, [0.2, 0.4, 0.6]);
    assert_eq!(d.gain, base.ecu.active_damping.gain, "not in the file");
    assert_eq!(s.ecu.friction_compensation.torque_nm, [0.5, 0.8]);
    assert_eq!(s.ecu.friction_compensation.speeds_kph, [0.0, 100.0]);
    assert_eq!(s.ecu.inertia_compensation.inertia_kgm2, [0.05, 0.04]);
    // Everything else is the base preset's.
    let mut rest = s.clone();
    rest.ecu = base.ecu.clone();
    assert_eq!(rest, base);
    assert_eq!(file.functions.len(), 3);
    assert_eq!(file.functions[0].long_name, "Assist");
    let damp = file
        .blocks
        .iter()
        .find(|b| b.name == "EPAS_ActDamp_CUR")
        .unwrap();
    assert_eq!(damp.functions, ["EPAS_Damping", "OEM_Other"]);
    assert_eq!(damp.unit_w.as_ref().unwrap().text, "N·m·s/rad");
}

#[test]
fn the_same_file_as_utf8_with_lf_reads_the_same() {
    let bytes = fs::read(HAND_WRITTEN).unwrap();
    let latin1: String = bytes.iter().map(|&b| char::from(b)).collect();
    let utf8 = latin1.replace("\r\n", "\n");
    let a = parse_dcm(&bytes, "a.dcm").unwrap();
    let b = parse_dcm(utf8.as_bytes(), "b.dcm").unwrap();
    assert_eq!(a, b);
    let with_bom = format!("\u{feff}{utf8}");
    assert_eq!(parse_dcm(with_bom.as_bytes(), "c.dcm").unwrap(), a);
}

#[test]
fn a_characteristic_of_the_wrong_type_or_unit_or_an_invalid_table_is_refused() {
    let base = default_setup().unwrap();
    let import = |text: &str| {
        let file = parse_dcm(text.as_bytes(), "x.dcm")?;
        import_into(&base, &file, "x.dcm").map(|_| ())
    };
    // (the file, what its refusal says)
    for (text, says) in [
        (
            "KENNLINIE EPAS_Bst_Gain_C 1\n ST/X 0\n WERT 1\nEND\n",
            "x.dcm: line 1: expected EPAS_Bst_Gain_C as a FESTWERT (the preset's `calibration.bst_gain`), found a KENNLINIE",
        ),
        (
            "FESTWERT EPAS_Bst_Gain_C\n EINHEIT_W \"%\"\n WERT 100\nEND\n",
            "line 2: EPAS_Bst_Gain_C: expected EINHEIT_W \"-\"",
        ),
        (
            "KENNLINIE EPAS_ActRet_CUR 2\n EINHEIT_X \"m/s\"\n ST/X 0 1\n WERT 0 0\nEND\n",
            "line 2: EPAS_ActRet_CUR: expected EINHEIT_X \"km/h\"",
        ),
        (
            "KENNLINIE EPAS_ActRet_CUR 2\n EINHEIT_W \"Nm/rad\"\n ST/X 0 1\n WERT 0 0\nEND\n",
            "expected EINHEIT_W \"Nm/deg\"",
        ),
        (
            "FESTWERT EPAS_Bst_Gain_C\n WERT 1\nEND\nFESTWERT EPAS_Bst_Gain_C\n WERT 2\nEND\n",
            "line 4: EPAS_Bst_Gain_C is given twice (first at line 1)",
        ),
        (
            "FESTWERT EPAS_Bst_Gain_C\n TEXT \"on\"\nEND\n",
            "line 2: expected numbers in FESTWERT EPAS_Bst_Gain_C, found text",
        ),
        // A map whose first breakpoint is not 0 N·m is not a valid BST table.
        (
            "KENNFELD EPAS_Bst_MAP 2 1\n ST/X 1 2\n ST/Y 0\n WERT 0 1\nEND\n",
            "EPAS_Bst_MAP (line 1) gives an invalid setup: at `ecu.bst.curves[0].swt_nm[0]`",
        ),
    ] {
        let e = import(text).unwrap_err();
        assert!(e.to_string().contains(says), "{e}");
    }
    // Speeds that go down: the preset's own validation, traced to the characteristic.
    let e = import("KENNLINIE EPAS_ActRet_CUR 3\n ST/X 0 50 40\n WERT 0 0 0\nEND\n").unwrap_err();
    assert!(matches!(e, CalibrationError::Invalid { .. }), "{e}");
    assert!(
        e.to_string().contains(
            "x.dcm: EPAS_ActRet_CUR (line 1) gives an invalid setup: at `ecu.active_return.speeds_kph[2]`"
        ),
        "{e}"
    );
    let e = import("FESTWERT OTHER\n WERT 1\nEND\n").unwrap_err();
    assert!(matches!(e, CalibrationError::NothingKnown { .. }), "{e}");
    assert!(e.to_string().contains("(the file has: OTHER)"), "{e}");
}

// ---------------------------------------------------------------------------------------------
// Through the binary

fn write_preset(dir: &TempDir, name: &str, setup: &Setup) -> PathBuf {
    let p = dir.path(name);
    fs::write(&p, serde_json::to_string_pretty(setup).unwrap()).unwrap();
    p
}

/// `dcm export` of the default preset into `dir`; returns the file and its text.
fn exported(dir: &TempDir) -> (PathBuf, String) {
    let dcm = dir.path("sedan.dcm");
    let out = assert_ok(&export_cli(None, &dcm), "export");
    assert!(
        out.contains("wrote ") && out.contains("10 characteristics"),
        "{out}"
    );
    assert!(
        out.contains("KENNFELD  EPAS_Bst_MAP             25 × 7"),
        "{out}"
    );
    (dcm.clone(), fs::read_to_string(&dcm).unwrap())
}

/// `dcm export [--preset PRESET] --out DCM`.
fn export_cli(preset: Option<&Path>, dcm: &Path) -> Output {
    let mut args: Vec<&OsStr> = vec!["dcm".as_ref(), "export".as_ref()];
    if let Some(p) = preset {
        args.extend([OsStr::new("--preset"), p.as_os_str()]);
    }
    args.extend([OsStr::new("--out"), dcm.as_os_str()]);
    epas(&args)
}

fn import_cli(dir: &TempDir, dcm: &Path, preset: Option<&Path>) -> (Output, PathBuf) {
    let out_path = dir.path("imported.json");
    let mut args: Vec<&OsStr> = vec!["dcm".as_ref(), "import".as_ref()];
    if let Some(p) = preset {
        args.extend([OsStr::new("--preset"), p.as_os_str()]);
    }
    args.extend([
        OsStr::new("--dcm"),
        dcm.as_os_str(),
        "--out".as_ref(),
        out_path.as_os_str(),
    ]);
    (epas(&args), out_path)
}

#[test]
fn the_binary_exports_and_imports_a_table_preset_unchanged() {
    let dir = TempDir::new("dcm", "cli-rt");
    let original = table_car();
    let preset = write_preset(&dir, "table.json", &original);
    let dcm = dir.path("table.dcm");
    let out = assert_ok(&export_cli(Some(&preset), &dcm), "export");
    assert!(!out.contains("is not a table"), "{out}");
    let text = fs::read_to_string(&dcm).unwrap();
    assert!(
        text.starts_with("* EPAS calibration of preset 'MidSedan-1800'"),
        "{text}"
    );
    assert!(text.contains("\nKONSERVIERUNG_FORMAT 2.0\n"));
    assert!(text.contains("\nFUNKTIONEN\n   FKT EPAS_Assist "));
    let (result, imported) = import_cli(&dir, &dcm, Some(&preset));
    let stdout = assert_ok(&result, "import");
    assert!(
        stdout.contains("applied 10 of the 10 characteristics"),
        "{stdout}"
    );
    assert!(
        stdout.contains(&format!("wrote {}", imported.display())),
        "{stdout}"
    );
    assert!(!stdout.contains("unknown"), "{stdout}");
    assert_eq!(load_setup(&imported).unwrap(), original);
}

#[test]
fn the_binary_reports_the_unknown_and_skipped_parts_of_the_hand_written_file() {
    let dir = TempDir::new("dcm", "cli-hand");
    let (result, imported) = import_cli(&dir, Path::new(HAND_WRITTEN), None);
    let stdout = assert_ok(&result, "import");
    for fragment in [
        "applied 7 of the 9 characteristics in",
        "KENNFELD  EPAS_Bst_MAP             line   24  -> ecu.bst.curves: form table, 3 curves × 6 SWT points",
        "unknown (not among the preset's calibration names, left out): 2",
        "FESTWERT  OEM_Mode_C               line   83",
        "KENNLINIE OEM_Other_CUR            line   87",
        "skipped: 5",
        "line   92: FESTWERTEBLOCK OEM_Block skipped",
    ] {
        assert!(stdout.contains(fragment), "lacks {fragment:?}:\n{stdout}");
    }
    let s = load_setup(&imported).unwrap();
    assert_eq!(s.ecu.active_return.gain, 1.2);
}

#[test]
fn the_binary_refuses_broken_files_with_the_file_and_line_and_exit_2() {
    let dir = TempDir::new("dcm", "cli-bad");
    let (_, good) = exported(&dir);
    let lines: Vec<&str> = good.lines().collect();
    let line_of = |prefix: &str| 1 + lines.iter().position(|l| l.starts_with(prefix)).unwrap();

    // One value short in the first BST row: the header says 25 × 7.
    let row_line = line_of("   ST/Y 20");
    // Drop the row's fifth value, whatever its digits (they are the exported curve's).
    let first_values = lines[row_line];
    let mut fields: Vec<&str> = first_values.split(' ').collect();
    assert!(
        first_values.starts_with("   WERT ") && fields.len() > 8,
        "{first_values}"
    );
    fields.remove(8);
    let short = good.replacen(first_values, &fields.join(" "), 1);
    // A BST map in newtons, where the tool writes N·m.
    let unit_line = line_of("   EINHEIT_W \"Nm\"");
    let newtons = good.replacen("   EINHEIT_W \"Nm\"", "   EINHEIT_W \"N\"", 1);
    // A decimal comma.
    let number_line = line_of("   WERT 0 0.02 0.015");
    let comma = good.replacen("WERT 0 0.02 0.015", "WERT 0 0,02 0.015", 1);
    // The last block without its END.
    let truncated = good.trim_end().strip_suffix("END").unwrap().to_owned();
    let last_block = 1 + lines
        .iter()
        .rposition(|l| l.starts_with("FESTWERT "))
        .unwrap();
    let last_line = truncated.lines().count();

    let cases: [(&str, String, Vec<String>); 4] = [
        (
            "short.dcm",
            short,
            vec![
                format!(
                    "short.dcm: line {row_line}: KENNFELD EPAS_Bst_MAP: expected 25 WERT values in the row ST/Y 20"
                ),
                "found 24".into(),
            ],
        ),
        (
            "newtons.dcm",
            newtons,
            vec![format!(
                "newtons.dcm: line {unit_line}: EPAS_Bst_MAP: expected EINHEIT_W \"Nm\" (also accepted: \"N·m\", \"N m\", \"N*m\"), found \"N\""
            )],
        ),
        (
            "comma.dcm",
            comma,
            vec![format!(
                "comma.dcm: line {number_line}: expected a finite number after `WERT` in KENNLINIE EPAS_ActRet_CUR, found `0,02`"
            )],
        ),
        (
            "truncated.dcm",
            truncated,
            vec![format!(
                "truncated.dcm: line {last_line}: expected `END` of FESTWERT EPAS_InertComp_Gain_C (line {last_block}), found the end of the file"
            )],
        ),
    ];
    for (name, contents, fragments) in cases {
        let path = dir.path(name);
        fs::write(&path, contents).unwrap();
        let (result, imported) = import_cli(&dir, &path, None);
        let fragments: Vec<&str> = fragments.iter().map(String::as_str).collect();
        assert_bad_input(&result, name, &fragments);
        assert!(!imported.exists(), "{name}: no preset is written");
    }

    let (result, _) = import_cli(&dir, &dir.path("missing.dcm"), None);
    assert_bad_input(
        &result,
        "missing",
        &["missing.dcm: cannot read the DCM file"],
    );
    let json = dir.path("preset.json");
    fs::write(&json, epas_tuner::setup::DEFAULT_PRESET_JSON).unwrap();
    let (result, _) = import_cli(&dir, &json, None);
    assert_bad_input(
        &result,
        "a preset given as the DCM",
        &["preset.json: line 1: expected a DCM block"],
    );
}

#[test]
fn the_dcm_help_has_examples() {
    let help = assert_ok(&epas(&["dcm", "--help"]), "dcm --help");
    assert!(
        help.contains("epas-tuner dcm export --preset presets/sedan.json --out sedan.dcm"),
        "{help}"
    );
    let help = assert_ok(&epas(&["dcm", "import", "--help"]), "dcm import --help");
    assert!(
        help.contains("Example:\n  epas-tuner dcm import --preset"),
        "{help}"
    );
}

#[test]
fn a_preset_with_bad_calibration_names_is_refused_before_any_file_is_written() {
    let dir = TempDir::new("dcm", "cli-names");
    let mut v: serde_json::Value =
        serde_json::from_str(epas_tuner::setup::DEFAULT_PRESET_JSON).unwrap();
    v["calibration"]["bst_gain"] = "EPAS Bst Gain".into();
    let preset = dir.path("p.json");
    fs::write(&preset, v.to_string()).unwrap();
    assert!(parse_setup(&v.to_string(), "p.json").is_err());
    let dcm = dir.path("x.dcm");
    let out = export_cli(Some(&preset), &dcm);
    assert_bad_input(
        &out,
        "bad name",
        &["at `calibration.bst_gain`: expected a DCM name"],
    );
    assert!(!dcm.exists());
}

#[test]
fn the_export_parses_as_the_values_it_was_written_from() {
    let setup = default_setup().unwrap();
    let file = export_setup(&setup).unwrap();
    let back = parse_dcm(write_dcm(&file).as_bytes(), "x.dcm").unwrap();
    assert_eq!(back.blocks.len(), file.blocks.len());
    for (a, b) in back.blocks.iter().zip(&file.blocks) {
        assert_eq!(a.values, b.values, "{}", a.name);
        assert_eq!(a.functions, b.functions);
    }
    let Values::Curve { x, w } = &back.blocks[2].values else {
        panic!("the active return curve")
    };
    assert_eq!(x, &setup.ecu.active_return.speeds_kph);
    assert_eq!(w, &setup.ecu.active_return.stiffness_nm_per_deg);
}

/// A deterministic xorshift generator, so a failing input can be rebuilt from its index.
struct Rng(u64);

impl Rng {
    fn below(&mut self, n: usize) -> usize {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 % n as u64) as usize
    }
}

#[test]
fn mutated_files_are_read_or_refused_with_the_file_never_a_panic() {
    const TOKENS: &[&str] = &[
        "",
        "nan",
        "inf",
        "1e999",
        "-1",
        "-0",
        "5e-324",
        "1e308",
        "END",
        "KENNFELD",
        "\"",
        "ST/Y",
        "ST/X",
        "WERT",
        "99999999999999999999",
        "0,5",
        "KENNLINIE X 0",
        "FESTWERT",
        "EINHEIT_W \"N\"",
        "TEXT \"a\"",
        "ST_TX/X a b",
        "FUNKTIONEN",
        "*",
        "\u{feff}",
        "°",
    ];
    let base = default_setup().unwrap();
    let exported = write_dcm(&export_setup(&table_car()).unwrap());
    let hand = fs::read(HAND_WRITTEN).unwrap();
    let hand: String = hand.iter().map(|&b| char::from(b)).collect();
    let (mut ok, mut refused) = (0, 0);
    for index in 0..3000u64 {
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15 ^ index.wrapping_mul(0x2545_F491_4F6C_DD1D) | 1);
        let source = if index % 2 == 0 { &exported } else { &hand };
        let mut lines: Vec<String> = source.lines().map(str::to_owned).collect();
        for _ in 0..1 + rng.below(3) {
            let i = rng.below(lines.len());
            match rng.below(5) {
                0 => {
                    lines.remove(i);
                }
                1 => {
                    let l = lines[i].clone();
                    lines.insert(i, l);
                }
                2 => {
                    let j = rng.below(lines.len());
                    lines.swap(i, j);
                }
                3 => {
                    let mut words: Vec<String> = lines[i].split(' ').map(str::to_owned).collect();
                    let w = rng.below(words.len());
                    words[w] = TOKENS[rng.below(TOKENS.len())].to_owned();
                    lines[i] = words.join(" ");
                }
                _ => lines.truncate(i),
            }
            if lines.is_empty() {
                break;
            }
        }
        let mut bytes = lines.join("\r\n").into_bytes();
        if rng.below(4) == 0 && !bytes.is_empty() {
            let at = rng.below(bytes.len());
            bytes.insert(at, [0xB0, 0xFF, b'"', 0][rng.below(4)]);
        }
        let result = std::panic::catch_unwind(|| {
            let file = parse_dcm(&bytes, "m.dcm")?;
            import_into(&base, &file, "m.dcm")
        });
        match result {
            Err(_) => panic!(
                "input {index} panicked:\n{}",
                String::from_utf8_lossy(&bytes)
            ),
            Ok(Ok(import)) => {
                ok += 1;
                assert!(epas_tuner::setup::validate::validate(&import.setup).is_ok());
            }
            Ok(Err(e)) => {
                refused += 1;
                assert!(e.to_string().starts_with("m.dcm: "), "input {index}: {e}");
            }
        }
    }
    // The mutations reach both outcomes.
    assert!(ok > 100 && refused > 100, "{ok} read, {refused} refused");
}
