//! Known-answer tests for the tyre model and the `.tir` reader (docs/model.md §3.5, §9.1).
//!
//! The public tyre files ship with the project in `presets/tyres/` (BSD-3, see its SOURCES.md),
//! so the tests read nothing outside the repository; a missing file is a failure, not a skip.

use std::path::PathBuf;

use epas_tuner::model::tyre::{LinearTyre, MfTyre, relax_tan_alpha};
use epas_tuner::setup::tir::{TirError, TirValue, load_tir, parse_tir};
use epas_tuner::setup::{MfCoefficients, MfVersion};

const DEG: f64 = std::f64::consts::PI / 180.0;

fn tyre_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("presets/tyres")
}

fn book_path() -> PathBuf {
    tyre_dir().join("PacejkaBook_Defaults.tir")
}

fn sedan_path() -> PathBuf {
    tyre_dir().join("Sedan_Pac02Tire.tir")
}

fn read(path: &PathBuf) -> String {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("the shipped tyre file {} must exist: {e}", path.display()))
}

/// PacejkaBook_Defaults as docs/model.md §9.1 uses it: offsets zeroed (they already are).
fn book() -> MfTyre {
    let mut c = load_tir(&book_path()).unwrap();
    c.zero_offsets();
    MfTyre::new(&c).unwrap()
}

/// docs/model.md §3.5 table A (MSC PAC2002 235/60R16), LFZO = 1, offsets zeroed.
fn table_a() -> MfCoefficients {
    let mut c = MfCoefficients {
        source: "MODEL.md §3.5 A".into(),
        version: MfVersion::Pac2002,
        ..MfCoefficients::default()
    };
    let values: &[(&str, f64)] = &[
        ("FNOMIN", 4850.0),
        ("UNLOADED_RADIUS", 0.344),
        ("LONGVL", 16.6),
        ("LFZO", 1.0),
        ("VERTICAL_STIFFNESS", 2.1e5),
        ("VXLOW", 1.0),
        ("PCY1", 1.3507),
        ("PDY1", 1.0489),
        ("PDY2", -0.18033),
        ("PDY3", -2.8821),
        ("PEY1", -0.0074722),
        ("PEY2", -0.0063208),
        ("PEY3", -9.9935),
        ("PEY4", -760.14),
        ("PKY1", -21.92),
        ("PKY2", 2.0012),
        ("PKY3", -0.024778),
        ("PHY1", 0.0026747),
        ("PHY2", 8.9094e-5),
        ("PHY3", 0.031415),
        ("PVY1", 0.037318),
        ("PVY2", -0.010049),
        ("PVY3", -0.32931),
        ("PVY4", -0.69553),
        ("PTY1", 2.1439),
        ("PTY2", 1.9829),
        ("QBZ1", 10.904),
        ("QBZ2", -1.8412),
        ("QBZ3", -0.52041),
        ("QBZ4", 0.039211),
        ("QBZ5", 0.41511),
        ("QBZ9", 8.9846),
        ("QBZ10", 0.0),
        ("QCZ1", 1.2136),
        ("QDZ1", 0.093509),
        ("QDZ2", -0.0092183),
        ("QDZ3", -0.057061),
        ("QDZ4", 0.73954),
        ("QDZ6", -0.0067783),
        ("QDZ7", 0.0052254),
        ("QDZ8", -0.18175),
        ("QDZ9", 0.029952),
        ("QEZ1", -1.5697),
        ("QEZ2", 0.33394),
        ("QEZ3", 0.0),
        ("QEZ4", 0.26711),
        ("QEZ5", -3.594),
        ("QHZ1", 0.0047326),
        ("QHZ2", 0.0026687),
        ("QHZ3", 0.11998),
        ("QHZ4", 0.059083),
    ];
    for &(k, v) in values {
        assert!(c.set_tir_key(k, v), "model must know {k}");
    }
    c.zero_offsets();
    c
}

/// Table A as docs/model.md §3.5's *derived* values were computed: docs/model.md §1's offsets zeroed,
/// PEY3 = 0 (the Fy spots and peak angles are reproduced only so) but QEZ4 kept (the table's
/// Mz peak is the larger, α < 0 side). `zero_offsets` zeroes PEY3 and QEZ4 as well, because
/// both are odd left/right terms, so the table's QEZ4 is restored here.
fn table_a_as_derived() -> MfCoefficients {
    MfCoefficients {
        qez4: 0.26711,
        ..table_a()
    }
}

#[track_caller]
fn assert_close(what: &str, got: f64, want: f64, tol: f64) {
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got}, want {want} ± {tol}"
    );
}

#[track_caller]
fn assert_rel(what: &str, got: f64, want: f64, rel: f64) {
    assert_close(what, got, want, rel * want.abs());
}

/// Maximises f over [a, b] (unimodal after a coarse scan), to ~1e-10 in the argument.
fn argmax(f: impl Fn(f64) -> f64, a: f64, b: f64) -> (f64, f64) {
    let n = 400;
    let (mut best, mut best_x) = (f64::NEG_INFINITY, a);
    for i in 0..=n {
        let x = a + (b - a) * i as f64 / n as f64;
        if f(x) > best {
            best = f(x);
            best_x = x;
        }
    }
    let h = (b - a) / n as f64;
    let (mut lo, mut hi) = (best_x - h, best_x + h);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    while hi - lo > 1e-10 {
        let x1 = hi - g * (hi - lo);
        let x2 = lo + g * (hi - lo);
        if f(x1) < f(x2) {
            lo = x1;
        } else {
            hi = x2;
        }
    }
    let x = 0.5 * (lo + hi);
    (x, f(x))
}

// ---------------------------------------------------------------- docs/model.md §9.1 identities

#[test]
fn book_cornering_stiffness_friction_and_shape() {
    let t = book();
    let f = t.lateral_factors(4000.0);
    assert_rel("Kyα(4000)", f.kya_n_per_rad, -48_000.0, 1e-9);
    assert_rel("Dy(4000)", f.dy_n, 4000.0, 1e-12);
    assert_rel("Cy", f.cy, 1.3, 1e-12);
    assert_close("By", f.by, -9.230769, 1e-6);
    assert_rel("By·Cy·Dy", f.by * f.cy * f.dy_n, f.kya_n_per_rad, 1e-9);
    // The slope at zero slip of the full formula is Kyα too.
    let h = 1e-7;
    let slope = (t.forces(4000.0, h).fy_n - t.forces(4000.0, -h).fy_n) / (2.0 * h);
    assert_rel("dFy/dα(0)", slope, -48_000.0, 1e-6);

    assert_rel("Kyα(2000)", t.cornering_stiffness(2000.0), -28_235.29, 1e-6);
    assert_rel("Kyα(6000)", t.cornering_stiffness(6000.0), -57_600.0, 1e-9);
    assert_rel("μy(2000)", t.mu_y(2000.0), 1.025, 1e-12);
    assert_rel("μy(6000)", t.mu_y(6000.0), 0.975, 1e-12);
    // Diagnostics field agrees.
    assert_eq!(t.forces(4000.0, 0.01).kya_n_per_rad, f.kya_n_per_rad);
}

#[test]
fn book_peak_and_asymptote() {
    let t = book();
    let (alpha, fy_max) = argmax(|a| -t.forces(4000.0, a.tan()).fy_n, 5.0 * DEG, 40.0 * DEG);
    assert_close("α_peak [°]", alpha / DEG, 15.942, 0.01);
    assert_rel("|Fy|max = Dy", fy_max, 4000.0, 1e-9);
    // Closed form of the peak: Cy·atan(|By| tan α) = π/2.
    let closed = ((std::f64::consts::PI / 2.6).tan() / (48_000.0 / 5200.0)).atan();
    assert_close("α_peak closed form [rad]", alpha, closed, 1e-8);

    let fy_90 = t.forces(4000.0, (89.9 * DEG).tan()).fy_n;
    let asymptote = 4000.0 * (1.3 * std::f64::consts::FRAC_PI_2).sin();
    assert_close("asymptote 3564 N", asymptote, 3564.0, 0.5);
    assert_rel("Fy(89.9°) → −Dy sin(Cy π/2)", fy_90, -asymptote, 1e-3);
}

#[test]
fn book_trail_mz_stiffness_and_relaxation() {
    let t = book();
    assert_rel("t0 [m]", t.peak_trail_m(4000.0), 0.03762, 1e-9);
    let h = 1e-6;
    let kmz = (t.forces(4000.0, h).mz_nm - t.forces(4000.0, -h).mz_nm) / (2.0 * h);
    assert_rel("Mz stiffness", kmz, 1805.76, 1e-6);
    assert_rel(
        "σα(4000) MF 6.1",
        t.relaxation_length_m(4000.0),
        0.480,
        1e-9,
    );
}

#[test]
fn book_spot_values() {
    let t = book();
    let table = [
        (0.5, -417.23, 15.624),
        (1.0, -824.75, 30.463),
        (2.0, -1577.46, 55.304),
        (5.0, -3090.98, 81.481),
        (10.0, -3880.58, 57.362),
    ];
    for (deg, fy, mz) in table {
        let f = t.forces(4000.0, (deg * DEG).tan());
        assert_rel(&format!("Fy({deg}°)"), f.fy_n, fy, 1e-3);
        assert_rel(&format!("Mz({deg}°)"), f.mz_nm, mz, 1e-3);
    }
}

#[test]
fn book_symmetry_and_signs() {
    let t = book();
    for fz in [1000.0, 4000.0, 7000.0] {
        for deg in [0.1, 0.5, 1.0, 3.0, 8.0, 20.0, 60.0] {
            let ta = (deg * DEG).tan();
            let p = t.forces(fz, ta);
            let n = t.forces(fz, -ta);
            assert_close("Fy symmetry", n.fy_n, -p.fy_n, 1e-9 * p.fy_n.abs());
            assert_close("Mz symmetry", n.mz_nm, -p.mz_nm, 1e-9 * p.mz_nm.abs());
            assert!(p.fy_n < 0.0 && n.fy_n > 0.0, "Fy·α < 0 at {deg}°, {fz} N");
            // Beyond ~30° the trail itself turns negative (Ct·atan(..) > π/2): that is the
            // Magic Formula, not a sign error, so the Mz sign is checked in the useful range.
            if deg <= 20.0 {
                assert!(p.mz_nm > 0.0 && n.mz_nm < 0.0, "Mz·α > 0 at {deg}°, {fz} N");
            }
        }
        assert_eq!(t.forces(fz, 0.0).fy_n, 0.0);
        assert_eq!(t.forces(fz, 0.0).mz_nm, 0.0);
    }
}

#[test]
fn wheel_lift_gives_zero_not_nan() {
    let t = book();
    for fz in [0.0, -1.0, -5000.0, f64::NAN] {
        let f = t.forces(fz, 0.1);
        assert_eq!((f.fy_n, f.mz_nm, f.kya_n_per_rad), (0.0, 0.0, 0.0));
    }
    // Tiny positive load: finite.
    let f = t.forces(1e-9, 0.2);
    assert!(f.fy_n.is_finite() && f.mz_nm.is_finite());
}

// ---------------------------------------------------------------- docs/model.md §3.5 table A

#[test]
fn pac2002_table_a_derived_rows() {
    let t = MfTyre::new(&table_a_as_derived()).unwrap();
    // (Fz, Kyα, μy, By, Fy_peak, α_peak°, t0 mm, Mz stiffness, Mz_peak, αMz_peak°, σα)
    let rows = [
        (
            4850.0, -85_019.0, 1.0489, -12.37, 5087.0, 10.6, 32.17, 2735.0, 88.2, 3.15, 0.593,
        ),
        (
            5121.0, -87_754.0, 1.0388, -12.21, 5320.0, 10.7, 33.78, 2964.0, 96.7, 3.18, 0.612,
        ),
        (
            3708.0, -70_887.0, 1.0914, -12.97, 4047.0, 10.1, 25.16, 1784.0, 55.1, 3.01, 0.495,
        ),
    ];
    for (fz, kya, mu, by, fy_pk, a_pk, t0_mm, kmz, mz_pk, amz_pk, sigma) in rows {
        let f = t.lateral_factors(fz);
        let tag = |s: &str| format!("{s} at {fz} N");
        // 1e-4: the 5121/3708 N entries are 1.3 and 2.3 N/rad off their own formula (by
        // hand: −87 755.3, −70 884.7; the loads were presumably rounded); 4850 N is exact.
        assert_rel(&tag("Kyα"), f.kya_n_per_rad, kya, 1e-4);
        assert_close(&tag("μy"), f.mu_y, mu, 5e-5);
        assert_close(&tag("By"), f.by, by, 5e-3);
        let (a, fy) = argmax(|a| -t.forces(fz, a.tan()).fy_n, 2.0 * DEG, 30.0 * DEG);
        assert_close(&tag("Fy,peak"), fy, fy_pk, 0.5);
        assert_close(&tag("α at Fy,peak [°]"), a / DEG, a_pk, 0.05);
        let t0 = t.peak_trail_m(fz);
        assert_close(&tag("t0 [mm]"), t0 * 1e3, t0_mm, 5e-3);
        assert_close(&tag("t0·|Kyα|"), t0 * f.kya_n_per_rad.abs(), kmz, 0.5);
        // QEZ4 (odd, kept) makes Mz differ between ±α; the table's Mz,peak is max |Mz|,
        // which lies on the α < 0 side.
        let (a, mz) = argmax(|a| -t.forces(fz, -a.tan()).mz_nm, 0.5 * DEG, 10.0 * DEG);
        let (_, mz_pos) = argmax(|a| t.forces(fz, a.tan()).mz_nm, 0.5 * DEG, 10.0 * DEG);
        assert!(mz > mz_pos, "α < 0 side has the larger |Mz| at {fz} N");
        assert_close(&tag("Mz,peak"), mz, mz_pk, 0.05);
        assert_close(&tag("α at Mz,peak [°]"), a / DEG, amz_pk, 5e-3);
        assert_close(&tag("σα"), t.relaxation_length_m(fz), sigma, 5e-4);
    }
}

#[test]
fn pac2002_table_a_spot_values() {
    let t = MfTyre::new(&table_a_as_derived()).unwrap();
    for (deg, fy, mz) in [
        (1.0, -1442.0, 45.1),
        (2.0, -2664.0, 76.3),
        (4.0, -4180.0, 80.4),
    ] {
        let f = t.forces(4850.0, (deg * DEG).tan());
        assert_close(&format!("Fy({deg}°)"), f.fy_n, fy, 0.5);
        assert_close(&format!("Mz({deg}°)"), f.mz_nm, mz, 0.05);
    }
}

#[test]
fn sedan_file_matches_table_a_with_lfzo_1() {
    let mut c = load_tir(&sedan_path()).unwrap();
    assert_eq!(c.version, MfVersion::Pac2002);
    assert_eq!(c.lfzo, 0.81);
    c.lfzo = 1.0;
    c.zero_offsets();
    let sedan = MfTyre::new(&c).unwrap();
    assert_close(
        "Kyα(4850)",
        sedan.cornering_stiffness(4850.0),
        -85_019.0,
        0.5,
    );
    let a = MfTyre::new(&table_a()).unwrap();
    for fz in [2000.0, 3708.0, 4850.0, 5121.0, 8000.0] {
        for deg in [-8.0, -1.0, 0.3, 1.0, 2.0, 4.0, 12.0] {
            let (x, y) = (
                sedan.forces(fz, (deg * DEG).tan()),
                a.forces(fz, (deg * DEG).tan()),
            );
            assert_close("Fy sedan vs A", x.fy_n, y.fy_n, 1e-9 * y.fy_n.abs());
            assert_close(
                "Mz sedan vs A",
                x.mz_nm,
                y.mz_nm,
                1e-9 * y.mz_nm.abs().max(1.0),
            );
        }
        assert_eq!(sedan.relaxation_length_m(fz), a.relaxation_length_m(fz));
    }
}

// ---------------------------------------------------------------- MF 6.1 vs PAC2002, linear

#[test]
fn mf61_kya_form_reduces_to_pac2002_at_pky4_2() {
    let pac = table_a();
    let mut mf = pac.clone();
    mf.version = MfVersion::Mf61;
    mf.lateral_stiffness = 1.5e5;
    mf.pky4 = 2.0;
    mf.pky5 = 0.0;
    let (tp, tm) = (MfTyre::new(&pac).unwrap(), MfTyre::new(&mf).unwrap());
    // Just below 2 the general sin(PKY4 atan x) branch runs: it must join continuously.
    mf.pky4 = 2.0 - 1e-12;
    let tg = MfTyre::new(&mf).unwrap();
    for fz in [500.0, 2000.0, 4850.0, 9000.0] {
        let k = tp.cornering_stiffness(fz);
        assert_rel(
            "MF6.1 PKY4=2 vs PAC2002",
            tm.cornering_stiffness(fz),
            k,
            1e-12,
        );
        assert_rel("general branch", tg.cornering_stiffness(fz), k, 1e-9);
        let ta = (3.0 * DEG).tan();
        assert_eq!(tm.forces(fz, ta).fy_n, tp.forces(fz, ta).fy_n);
    }
    // A real MF 6.2 exponent (TNO car205: PKY4 = 1.9896) follows the closed form.
    mf.pky4 = 1.9896;
    let t = MfTyre::new(&mf).unwrap();
    let fz: f64 = 6000.0;
    let want = -21.92 * 4850.0 * (1.9896 * (fz / (2.0012 * 4850.0)).atan()).sin();
    assert_rel(
        "MF6.1 Kyα PKY4 = 1.9896",
        t.cornering_stiffness(fz),
        want,
        1e-12,
    );
    // MF 6.x relaxation: |Kyα| / LATERAL_STIFFNESS.
    assert_rel(
        "σα MF6",
        t.relaxation_length_m(fz),
        want.abs() / 1.5e5,
        1e-12,
    );
}

#[test]
fn linear_tyre_uses_static_stiffness() {
    let t = book();
    let lin = LinearTyre::from_mf(&t, 4000.0);
    assert_rel("linear Kyα", lin.kya_n_per_rad, -48_000.0, 1e-9);
    let f = lin.forces(3000.0, 0.05);
    assert_rel("linear Fy", f.fy_n, -2400.0, 1e-12);
    assert_eq!(f.mz_nm, 0.0);
    assert_eq!(lin.forces(0.0, 0.05).fy_n, 0.0);
}

// ---------------------------------------------------------------- relaxation

#[test]
fn relaxation_step_reaches_63_percent_at_sigma() {
    let t = book();
    let sigma = t.relaxation_length_m(4000.0);
    let (v, dt) = (10.0, 1e-3);
    let steps = (sigma / (v * dt)).round() as usize;
    assert_eq!(steps, 48);
    let kinematic = (2.0 * DEG).tan();
    let mut state = 0.0;
    for _ in 0..steps {
        state = relax_tan_alpha(state, kinematic, v, sigma, dt);
    }
    assert_rel(
        "response at distance σα",
        state / kinematic,
        1.0 - (-1f64).exp(),
        0.01,
    );
    // Unconditionally stable: a huge step lands on the kinematic value, never overshoots.
    let s = relax_tan_alpha(0.0, kinematic, 50.0, sigma, 10.0);
    assert!(s > 0.0 && s <= kinematic);
}

// ---------------------------------------------------------------- parser

#[test]
fn shipped_files_parse() {
    let book = load_tir(&book_path()).unwrap();
    assert_eq!(book.version, MfVersion::Mf61);
    assert_eq!(book.fnomin, 4000.0);
    assert_eq!(book.unloaded_radius, 0.3135);
    assert_eq!(book.lateral_stiffness, 100_000.0);
    assert_eq!(book.vxlow, 1.0);
    assert_eq!(book.longvl, 16.7);
    assert_eq!(book.pky1, -15.0);
    assert_eq!(book.qdz8, -0.05);
    assert!(book.source.contains("PacejkaBook_Defaults.tir"));

    let sedan = load_tir(&sedan_path()).unwrap();
    assert_eq!(sedan.version, MfVersion::Pac2002);
    assert_eq!(sedan.fnomin, 4850.0);
    assert_eq!(sedan.unloaded_radius, 0.344);
    assert_eq!(sedan.longvl, 16.6);
    assert_eq!(sedan.pty2, 1.9829);
    assert_eq!(sedan.phy2, 8.9094e-5); // written as 8.9094e-005
}

#[test]
fn line_endings_do_not_matter() {
    for path in [book_path(), sedan_path()] {
        let original = read(&path);
        let lf = original.replace("\r\n", "\n");
        let crlf = lf.replace('\n', "\r\n");
        assert!(!lf.contains('\r'));
        let a = parse_tir(&lf, "x.tir").unwrap().to_coefficients().unwrap();
        let b = parse_tir(&crlf, "x.tir")
            .unwrap()
            .to_coefficients()
            .unwrap();
        let c = parse_tir(&original, "x.tir")
            .unwrap()
            .to_coefficients()
            .unwrap();
        assert_eq!(a, b);
        assert_eq!(a, c);
    }
}

#[test]
fn comments_quotes_tables_and_unknown_keys() {
    let text = read(&book_path()).replace(
        "[MODEL]\r\n",
        "[MODEL]\r\nDESCRIPTION = 'a tyre $ with ! spaces'   $ trailing comment\r\n! KEY_IN_COMMENT = 3\r\n",
    );
    let f = parse_tir(&text, "book.tir").unwrap();
    assert_eq!(f.get_text("DESCRIPTION"), Some("a tyre $ with ! spaces"));
    assert!(f.get("KEY_IN_COMMENT").is_none());
    // Trailing `$` comment after a number.
    assert_eq!(f.get_f64("FITTYP"), Some(61.0));
    assert_eq!(f.get_text("TYRESIDE"), Some("Left"));
    // Unknown keys are kept, with their section and line.
    let yaw = f.get_in("STRUCTURAL", "YAW_STIFFNESS").unwrap();
    assert_eq!(yaw.value, TirValue::Number(5000.0));
    assert!(f.unknown_entries().any(|e| e.key == "YAW_STIFFNESS"));
    assert!(!f.unknown_entries().any(|e| e.key == "PKY1"));
    // Same key in two sections.
    assert_eq!(
        f.get_in("UNITS", "MASS").unwrap().value.as_text(),
        Some("kg")
    );
    assert_eq!(
        f.get_in("INERTIA", "MASS").unwrap().value.as_f64(),
        Some(9.3)
    );
    assert!(f.to_coefficients().is_ok());

    // Chrono's file: `!` lines, a [SHAPE] table with a {..} header and number rows.
    let f = parse_tir(&read(&sedan_path()), "sedan.tir").unwrap();
    assert!(f.get("CONTACT_MODEL").is_none());
    assert!(f.section("SHAPE").unwrap().entries.is_empty());
    assert_eq!(f.get_text("PROPERTY_FILE_FORMAT"), Some("PAC2002"));
    assert_eq!(f.get_f64("MBELT"), Some(5.4));
}

// ---------------------------------------------------------------- bad input

#[test]
fn truncated_file_names_a_missing_key() {
    let text = read(&book_path());
    let mut cut = text.len() * 2 / 5;
    while !text.is_char_boundary(cut) {
        cut -= 1;
    }
    let err = parse_tir(&text[..cut], "cut.tir")
        .and_then(|f| f.to_coefficients())
        .unwrap_err();
    assert!(matches!(err, TirError::MissingKey { .. }), "{err:?}");
    let msg = err.to_string();
    assert!(msg.contains("cut.tir"), "{msg}");
    assert!(msg.contains("missing required key PCY1"), "{msg}");
    // The lateral section is not in the first 40 %: the message says so.
    assert!(
        msg.contains("[LATERAL_COEFFICIENTS] (section absent)"),
        "{msg}"
    );
}

#[test]
fn missing_key_points_at_its_section_line() {
    let text = read(&sedan_path());
    let without: String = text
        .split_inclusive('\n')
        .filter(|l| !l.starts_with("PKY1 "))
        .collect();
    let err = parse_tir(&without, "s.tir")
        .unwrap()
        .to_coefficients()
        .unwrap_err();
    let line = text
        .lines()
        .position(|l| l.starts_with("[LATERAL_COEFFICIENTS]"))
        .unwrap()
        + 1;
    assert_eq!(
        err.to_string(),
        format!("file s.tir: [LATERAL_COEFFICIENTS] (line {line}): missing required key PKY1")
    );
}

#[test]
fn every_truncation_is_an_error_or_ok_never_a_panic() {
    for path in [book_path(), sedan_path()] {
        let text = read(&path);
        for cut in (0..text.len()).step_by(37) {
            if let Ok(file) = parse_tir(&text[..cut], "t.tir") {
                // Converting must not panic either; most cuts miss required keys.
                let _ = file.to_coefficients();
            }
        }
    }
}

#[test]
fn non_numeric_value_names_key_and_line() {
    let text = read(&book_path());
    let line = text.lines().position(|l| l.starts_with("PKY1 ")).unwrap() + 1;
    let bad = text.replacen(
        "=    -15            $Maximum",
        "=    abc            $Maximum",
        1,
    );
    assert_ne!(bad, text);
    let err = load_or_parse(&bad, "bad.tir");
    assert!(
        matches!(&err, TirError::NotANumber { key, line: l, found, .. } if key == "PKY1" && *l == line && found == "abc"),
        "{err:?}"
    );
    let msg = err.to_string();
    for part in ["bad.tir", &format!("line {line}"), "PKY1", "abc"] {
        assert!(msg.contains(part), "`{part}` not in: {msg}");
    }
}

#[test]
fn unterminated_quote_is_reported() {
    let text = read(&book_path());
    let line = text
        .lines()
        .position(|l| l.starts_with("TYRESIDE"))
        .unwrap()
        + 1;
    let bad = text.replacen("'Left'", "'Left", 1);
    let err = load_or_parse(&bad, "quote.tir");
    assert!(
        matches!(err, TirError::UnterminatedQuote { line: l, .. } if l == line),
        "{err:?}"
    );
    let msg = err.to_string();
    assert!(
        msg.contains("quote.tir") && msg.contains(&format!("line {line}")),
        "{msg}"
    );
}

#[test]
fn unreadable_file_names_path() {
    let path = tyre_dir().join("does_not_exist.tir");
    let err = load_tir(&path).unwrap_err();
    assert!(matches!(err, TirError::Io { .. }));
    assert!(err.to_string().contains("does_not_exist.tir"));
}

#[test]
fn unknown_version_is_an_error() {
    let text = read(&book_path()).replace("FITTYP                   =    61", "FITTYP = 7");
    let err = load_or_parse(&text, "v.tir");
    assert!(matches!(err, TirError::UnknownVersion { .. }), "{err:?}");
    assert!(err.to_string().contains("v.tir"));
}

fn load_or_parse(text: &str, label: &str) -> TirError {
    match parse_tir(text, label) {
        Ok(f) => f.to_coefficients().unwrap_err(),
        Err(e) => e,
    }
}
