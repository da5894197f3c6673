//! Preset files: parsing with field paths, validation, atomic saving, the embedded default
//! preset, and parameter access by stable path (`ecu.bst.curves[5].a`) for the optimiser and
//! the GUI.
//!
//! Every error names the file (or a label for in-memory text), the JSON field path and what
//! was expected, because the CLI prints it verbatim with exit code 2.

use std::collections::HashSet;
use std::fmt;
use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use serde::Deserialize;
use serde_json::Value;

use super::params::*;
use super::plan::{AmplitudeSpec, CaseGroup, Direction, TestPlan, split_inner_path};
use super::tyre::{MfCoefficients, TyreSource};

/// The default setup "MidSedan-1800", embedded in the binary.
pub const DEFAULT_PRESET_JSON: &str = include_str!("../../presets/sedan.json");

/// File label used for errors of the embedded default preset.
pub const DEFAULT_PRESET_LABEL: &str = "embedded default preset (presets/sedan.json)";

/// One validation problem: where, what was expected and what was found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Problem {
    /// JSON field path, e.g. `ecu.bst.curves[3].swt_nm`.
    pub path: String,
    /// What a valid value looks like, e.g. "a number > 0".
    pub expected: String,
    /// What the setup holds instead.
    pub found: String,
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "at `{}`: expected {}, found {}",
            self.path, self.expected, self.found
        )
    }
}

/// Everything that can go wrong reading, checking, writing or editing a setup.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    /// The file could not be read or written.
    #[error("{file}: cannot {action}: {source}")]
    Io {
        file: String,
        /// "read", "write the temporary file", "replace the file", …
        action: String,
        #[source]
        source: io::Error,
    },
    /// Not well-formed JSON.
    #[error("{file}: not valid JSON at line {line} column {column}: {message}")]
    Json {
        file: String,
        line: usize,
        column: usize,
        message: String,
    },
    /// Well-formed JSON that does not fit the preset schema: unknown key, wrong type, missing
    /// field. `message` is serde's, which says what was expected and where (line, column).
    #[error("{file}: at `{path}`: {message}")]
    Parse {
        file: String,
        path: String,
        message: String,
    },
    /// The `format` number is missing or not the one this version reads.
    #[error(
        "{file}: at `format`: expected {expected} (the preset format this version reads), found {found}"
    )]
    Format {
        file: String,
        expected: u32,
        found: String,
    },
    /// The setup parsed but its values are not usable; `problems` holds all of them, in order.
    #[error("{file}: invalid setup: {}", list_problems(.problems))]
    Invalid {
        file: String,
        problems: Vec<Problem>,
    },
    /// A parameter path of `get_param` / `set_param` does not lead to a number.
    #[error("parameter `{path}`: {problem}")]
    Param { path: String, problem: String },
}

impl SetupError {
    /// The validation problems, if this is a validation error (empty otherwise).
    pub fn problems(&self) -> &[Problem] {
        match self {
            SetupError::Invalid { problems, .. } => problems,
            _ => &[],
        }
    }
}

fn list_problems(problems: &[Problem]) -> String {
    let Some(first) = problems.first() else {
        return "no problems recorded".to_owned();
    };
    let mut text = first.to_string();
    if problems.len() > 1 {
        let rest: Vec<&str> = problems[1..]
            .iter()
            .take(5)
            .map(|p| p.path.as_str())
            .collect();
        let more = if problems.len() > 6 { ", …" } else { "" };
        text.push_str(&format!(
            " (and {} more: `{}`{more})",
            problems.len() - 1,
            rest.join("`, `")
        ));
    }
    text
}

// ---------------------------------------------------------------------------------------------
// Loading

/// Only the `format` key, read before the full schema so a newer preset gets a format error
/// rather than a confusing unknown-key error.
#[derive(Deserialize)]
struct FormatProbe {
    format: Option<Value>,
}

/// Parses and validates a preset from JSON text; `label` names the source in errors.
pub fn parse_setup(json: &str, label: &str) -> Result<Setup, SetupError> {
    let probe: FormatProbe = serde_json::from_str(json).map_err(|e| json_error(label, e))?;
    match probe.format {
        Some(Value::Number(n)) if n.as_u64() == Some(u64::from(PRESET_FORMAT)) => {}
        other => {
            return Err(SetupError::Format {
                file: label.to_owned(),
                expected: PRESET_FORMAT,
                found: other.map_or_else(|| "no `format` key".to_owned(), |v| v.to_string()),
            });
        }
    }
    let mut de = serde_json::Deserializer::from_str(json);
    let setup: Setup = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let mut path = e.path().to_string();
        let mut message = e.into_inner().to_string();
        // A case group whose `manoeuvre` key is not first was buffered; its inner path is in
        // the message (see `plan::CaseGroupVisitor`).
        if let Some((inner, rest)) = split_inner_path(&message) {
            path = format!("{path}.{inner}");
            message = rest.to_owned();
        }
        SetupError::Parse {
            file: label.to_owned(),
            path: display_path(&path),
            message,
        }
    })?;
    de.end().map_err(|e| json_error(label, e))?;
    let problems = validation_problems(&setup);
    if problems.is_empty() {
        Ok(setup)
    } else {
        Err(SetupError::Invalid {
            file: label.to_owned(),
            problems,
        })
    }
}

/// Reads, parses and validates a preset file. A `.tir` tyre path must name an existing file
/// (resolved against the preset's folder, see [`resolve_tyre_path`]).
pub fn load_setup(path: &Path) -> Result<Setup, SetupError> {
    let label = path.display().to_string();
    let json = fs::read_to_string(path).map_err(|source| SetupError::Io {
        file: label.clone(),
        action: "read".to_owned(),
        source,
    })?;
    let setup = parse_setup(&json, &label)?;
    let mut problems = Vec::new();
    for (axle, source) in [("front", &setup.tyres.front), ("rear", &setup.tyres.rear)] {
        if let TyreSource::TirFile(p) = source {
            let resolved = resolve_tyre_path(Some(path), p);
            if !resolved.is_file() {
                problems.push(Problem {
                    path: format!("tyres.{axle}.tir_file"),
                    expected: "the path of an existing .tir file, relative to the preset's folder"
                        .to_owned(),
                    found: format!("{p:?} (resolved to {})", resolved.display()),
                });
            }
        }
    }
    if problems.is_empty() {
        Ok(setup)
    } else {
        Err(SetupError::Invalid {
            file: label,
            problems,
        })
    }
}

/// The embedded default setup. A unit test proves it parses and validates.
pub fn default_setup() -> Result<Setup, SetupError> {
    parse_setup(DEFAULT_PRESET_JSON, DEFAULT_PRESET_LABEL)
}

/// Where a `.tir` path of a preset points: absolute paths as they are, relative ones against
/// the preset's folder (or the working directory for a preset that has no file).
pub fn resolve_tyre_path(preset_path: Option<&Path>, p: &str) -> PathBuf {
    let tir = Path::new(p);
    if tir.is_absolute() {
        return tir.to_path_buf();
    }
    match preset_path.and_then(Path::parent) {
        Some(dir) => dir.join(tir),
        None => tir.to_path_buf(),
    }
}

fn json_error(label: &str, e: serde_json::Error) -> SetupError {
    if e.is_data() {
        // Valid JSON, but not an object at the top level (or `format` given twice).
        SetupError::Parse {
            file: label.to_owned(),
            path: display_path("."),
            message: e
                .to_string()
                .replace("struct FormatProbe", "a preset object"),
        }
    } else {
        SetupError::Json {
            file: label.to_owned(),
            line: e.line(),
            column: e.column(),
            message: e.to_string(),
        }
    }
}

/// serde_path_to_error writes the root as "."; a reader understands "(top level)" better.
fn display_path(path: &str) -> String {
    if path == "." || path.is_empty() {
        "(top level)".to_owned()
    } else {
        path.to_owned()
    }
}

// ---------------------------------------------------------------------------------------------
// Saving

/// Writes the setup as pretty JSON, atomically: a temporary file in the same folder, fsync,
/// then a rename over the target. A failed save leaves the old file untouched. An invalid
/// setup is refused, so a saved preset always loads again.
pub fn save_setup_atomic(setup: &Setup, path: &Path) -> Result<(), SetupError> {
    save_with_hook(setup, path, |_| Ok(()))
}

/// [`save_setup_atomic`] with a hook between the synced temporary file and the rename, so a
/// test can make that step fail.
fn save_with_hook(
    setup: &Setup,
    path: &Path,
    before_rename: impl FnOnce(&Path) -> io::Result<()>,
) -> Result<(), SetupError> {
    let label = path.display().to_string();
    let problems = validation_problems(setup);
    if !problems.is_empty() {
        return Err(SetupError::Invalid {
            file: label,
            problems,
        });
    }
    let io_error = |action: &str, source: io::Error| SetupError::Io {
        file: label.clone(),
        action: action.to_owned(),
        source,
    };
    let mut json = serde_json::to_string_pretty(setup)
        .map_err(|e| io_error("serialize the setup", io::Error::other(e)))?;
    json.push('\n');

    let file_name = path.file_name().ok_or_else(|| {
        io_error(
            "write",
            io::Error::new(io::ErrorKind::InvalidInput, "the path names no file"),
        )
    })?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    // Unique per process and call, so concurrent saves never share a temporary file.
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let tmp = dir.join(format!(
        ".{}.tmp-{}-{}",
        file_name.to_string_lossy(),
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));

    let result = (|| {
        let mut file = fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
            .map_err(|e| io_error("create the temporary file", e))?;
        // Keep the old file's permissions (best effort: there may be no old file).
        if let Ok(meta) = fs::metadata(path) {
            let _ = file.set_permissions(meta.permissions());
        }
        file.write_all(json.as_bytes())
            .map_err(|e| io_error("write the temporary file", e))?;
        file.sync_all()
            .map_err(|e| io_error("sync the temporary file", e))?;
        drop(file);
        before_rename(&tmp).map_err(|e| io_error("replace the file", e))?;
        fs::rename(&tmp, path).map_err(|e| io_error("replace the file", e))
    })();
    if result.is_err() {
        // The temporary file is ours; removing it is cleanup, its failure changes nothing.
        let _ = fs::remove_file(&tmp);
        return result;
    }
    // Make the rename itself durable. Not possible on every platform, and the data are
    // already safe, so a failure here is not reported.
    #[cfg(unix)]
    if let Ok(d) = fs::File::open(&dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Validation

/// Checks a setup; on failure the error holds every problem (file label "setup").
pub fn validate(setup: &Setup) -> Result<(), SetupError> {
    let problems = validation_problems(setup);
    if problems.is_empty() {
        Ok(())
    } else {
        Err(SetupError::Invalid {
            file: "setup".to_owned(),
            problems,
        })
    }
}

/// All validation problems of a setup, in field order (empty = valid). For the GUI.
pub fn validation_problems(setup: &Setup) -> Vec<Problem> {
    let mut c = Checker::default();
    if setup.format != PRESET_FORMAT {
        c.push(
            "format",
            format!("{PRESET_FORMAT}"),
            setup.format.to_string(),
        );
    }
    check_vehicle(&mut c, &setup.vehicle);
    check_tyre(&mut c, "tyres.front", &setup.tyres.front);
    check_tyre(&mut c, "tyres.rear", &setup.tyres.rear);
    check_steering(&mut c, &setup.steering);
    check_ecu(&mut c, &setup.ecu);
    check_options(&mut c, &setup.options);
    check_plan(&mut c, &setup.test_plan);
    for (id, t) in &setup.targets {
        let p = format!("targets.{id}");
        if id.trim().is_empty() {
            c.push(&p, "a non-empty metric id", format!("{id:?}"));
        }
        if c.finite(&format!("{p}.min"), t.min) && c.finite(&format!("{p}.max"), t.max) {
            c.require(
                t.min < t.max,
                &format!("{p}.max"),
                format!("greater than min ({})", t.min),
                t.max,
            );
        }
        c.non_negative(&format!("{p}.weight"), t.weight);
    }
    c.problems
}

/// Collects problems; each check returns whether the value passed.
#[derive(Default)]
struct Checker {
    problems: Vec<Problem>,
}

impl Checker {
    fn push(&mut self, path: &str, expected: impl Into<String>, found: impl Into<String>) {
        self.problems.push(Problem {
            path: path.to_owned(),
            expected: expected.into(),
            found: found.into(),
        });
    }

    fn require(&mut self, ok: bool, path: &str, expected: impl Into<String>, v: f64) -> bool {
        if !ok {
            self.push(path, expected, v.to_string());
        }
        ok
    }

    fn finite(&mut self, path: &str, v: f64) -> bool {
        self.require(v.is_finite(), path, "a finite number", v)
    }

    fn positive(&mut self, path: &str, v: f64) -> bool {
        self.require(v.is_finite() && v > 0.0, path, "a finite number > 0", v)
    }

    fn non_negative(&mut self, path: &str, v: f64) -> bool {
        self.require(v.is_finite() && v >= 0.0, path, "a finite number >= 0", v)
    }

    /// A speed/breakpoint axis: at least one point, finite, >= 0, strictly increasing.
    fn axis(&mut self, path: &str, xs: &[f64]) -> bool {
        if xs.is_empty() {
            self.push(path, "at least one value", "an empty list");
            return false;
        }
        let mut ok = true;
        for (i, &x) in xs.iter().enumerate() {
            ok &= self.non_negative(&format!("{path}[{i}]"), x);
            if i > 0 && x.is_finite() && xs[i - 1].is_finite() && x <= xs[i - 1] {
                self.push(
                    &format!("{path}[{i}]"),
                    format!("strictly increasing values (greater than {})", xs[i - 1]),
                    x.to_string(),
                );
                ok = false;
            }
        }
        ok
    }

    /// A table column that must have as many entries as its axis.
    fn same_len(&mut self, path: &str, len: usize, axis_name: &str, axis_len: usize) -> bool {
        if len != axis_len {
            self.push(
                path,
                format!("as many values as `{axis_name}` ({axis_len})"),
                format!("{len} values"),
            );
        }
        len == axis_len
    }
}

fn at(prefix: &str, key: &str) -> String {
    format!("{prefix}.{key}")
}

fn check_vehicle(c: &mut Checker, v: &VehicleParams) {
    let p = "vehicle";
    c.positive(&at(p, "mass_kg"), v.mass_kg);
    if c.positive(&at(p, "wheelbase_m"), v.wheelbase_m)
        && c.finite(&at(p, "cog_to_front_axle_m"), v.cog_to_front_axle_m)
    {
        c.require(
            v.cog_to_front_axle_m > 0.0 && v.cog_to_front_axle_m < v.wheelbase_m,
            &at(p, "cog_to_front_axle_m"),
            format!("a number in (0, wheelbase_m = {})", v.wheelbase_m),
            v.cog_to_front_axle_m,
        );
    }
    c.positive(&at(p, "cog_height_m"), v.cog_height_m);
    c.positive(&at(p, "track_front_m"), v.track_front_m);
    c.positive(&at(p, "track_rear_m"), v.track_rear_m);
    c.positive(&at(p, "yaw_inertia_kgm2"), v.yaw_inertia_kgm2);
    c.positive(&at(p, "roll_inertia_kgm2"), v.roll_inertia_kgm2);
    let uf = c.positive(&at(p, "unsprung_mass_front_kg"), v.unsprung_mass_front_kg);
    let ur = c.positive(&at(p, "unsprung_mass_rear_kg"), v.unsprung_mass_rear_kg);
    if uf && ur && v.mass_kg.is_finite() {
        // The sprung mass m − m_uf − m_ur carries the roll DOF.
        let unsprung = v.unsprung_mass_front_kg + v.unsprung_mass_rear_kg;
        if unsprung >= v.mass_kg {
            c.push(
                &at(p, "unsprung_mass_rear_kg"),
                format!(
                    "unsprung_mass_front_kg + unsprung_mass_rear_kg < mass_kg ({})",
                    v.mass_kg
                ),
                format!("a sum of {unsprung}"),
            );
        }
    }
    c.positive(&at(p, "unsprung_cog_height_m"), v.unsprung_cog_height_m);
    c.finite(
        &at(p, "roll_centre_height_front_m"),
        v.roll_centre_height_front_m,
    );
    c.finite(
        &at(p, "roll_centre_height_rear_m"),
        v.roll_centre_height_rear_m,
    );
    let kf = c.non_negative(
        &at(p, "roll_stiffness_front_nm_per_rad"),
        v.roll_stiffness_front_nm_per_rad,
    );
    let kr = c.non_negative(
        &at(p, "roll_stiffness_rear_nm_per_rad"),
        v.roll_stiffness_rear_nm_per_rad,
    );
    if kf && kr && v.roll_stiffness_front_nm_per_rad + v.roll_stiffness_rear_nm_per_rad <= 0.0 {
        c.push(
            &at(p, "roll_stiffness_front_nm_per_rad"),
            "a total roll stiffness (front + rear) > 0",
            "0 at both axles",
        );
    }
    c.non_negative(
        &at(p, "roll_damping_front_nms_per_rad"),
        v.roll_damping_front_nms_per_rad,
    );
    c.non_negative(
        &at(p, "roll_damping_rear_nms_per_rad"),
        v.roll_damping_rear_nms_per_rad,
    );
    c.finite(
        &at(p, "compliance_steer_front_deg_per_kn"),
        v.compliance_steer_front_deg_per_kn,
    );
    c.finite(
        &at(p, "compliance_steer_rear_deg_per_kn"),
        v.compliance_steer_rear_deg_per_kn,
    );
    c.finite(
        &at(p, "roll_steer_front_deg_per_deg"),
        v.roll_steer_front_deg_per_deg,
    );
    c.finite(
        &at(p, "roll_steer_rear_deg_per_deg"),
        v.roll_steer_rear_deg_per_deg,
    );
    c.non_negative(&at(p, "drag_area_m2"), v.drag_area_m2);
    c.non_negative(&at(p, "air_density_kg_per_m3"), v.air_density_kg_per_m3);
    let s = &v.speed_controller;
    let p = "vehicle.speed_controller";
    c.non_negative(&at(p, "kp_n_per_mps"), s.kp_n_per_mps);
    c.non_negative(&at(p, "ki_n_per_m"), s.ki_n_per_m);
    c.positive(&at(p, "max_force_n"), s.max_force_n);
}

fn check_tyre(c: &mut Checker, prefix: &str, source: &TyreSource) {
    match source {
        TyreSource::TirFile(path) => {
            if path.trim().is_empty() {
                c.push(
                    &at(prefix, "tir_file"),
                    "the path of a .tir file",
                    "an empty string",
                );
            }
        }
        TyreSource::Coefficients(mf) => check_mf(c, &at(prefix, "coefficients"), mf),
    }
}

fn check_mf(c: &mut Checker, p: &str, mf: &MfCoefficients) {
    for key in MfCoefficients::KEYS {
        if let Some(v) = mf.get(key) {
            c.finite(&at(p, key), v);
        }
    }
    c.positive(&at(p, "fnomin_n"), mf.fnomin);
    c.positive(&at(p, "unloaded_radius_m"), mf.unloaded_radius);
    c.positive(&at(p, "PCY1"), mf.pcy1);
    c.positive(&at(p, "PDY1"), mf.pdy1);
    // LFZO scales the nominal load, which divides in dfz.
    c.positive(&at(p, "LFZO"), mf.lfzo);
    c.positive(&at(p, "vxlow_mps"), mf.vxlow);
    c.positive(&at(p, "longvl_mps"), mf.longvl);
    for key in [
        "lateral_stiffness_n_per_m",
        "vertical_stiffness_n_per_m",
        "nompres_pa",
        "inflpres_pa",
    ] {
        if let Some(v) = mf.get(key) {
            c.non_negative(&at(p, key), v);
        }
    }
}

fn check_steering(c: &mut Checker, s: &SteeringParams) {
    let p = "steering";
    c.positive(
        &at(p, "torsion_bar_stiffness_nm_per_deg"),
        s.torsion_bar_stiffness_nm_per_deg,
    );
    c.non_negative(
        &at(p, "torsion_bar_damping_nms_per_rad"),
        s.torsion_bar_damping_nms_per_rad,
    );
    c.positive(&at(p, "rack_travel_per_rev_mm"), s.rack_travel_per_rev_mm);
    c.positive(&at(p, "steering_arm_m"), s.steering_arm_m);
    c.positive(&at(p, "rack_mass_kg"), s.rack_mass_kg);
    c.non_negative(&at(p, "pinion_inertia_kgm2"), s.pinion_inertia_kgm2);
    c.non_negative(&at(p, "kingpin_inertia_kgm2"), s.kingpin_inertia_kgm2);
    c.non_negative(&at(p, "motor_inertia_kgm2"), s.motor_inertia_kgm2);
    c.positive(&at(p, "belt_ratio"), s.belt_ratio);
    c.positive(&at(p, "ballscrew_lead_mm"), s.ballscrew_lead_mm);
    c.require(
        s.assist_efficiency > 0.0 && s.assist_efficiency <= 1.0,
        &at(p, "assist_efficiency"),
        "a number in (0, 1]",
        s.assist_efficiency,
    );
    c.non_negative(&at(p, "rack_damping_ns_per_m"), s.rack_damping_ns_per_m);
    c.non_negative(
        &at(p, "motor_damping_nms_per_rad"),
        s.motor_damping_nms_per_rad,
    );
    c.finite(&at(p, "caster_trail_m"), s.caster_trail_m);
    c.finite(&at(p, "scrub_radius_m"), s.scrub_radius_m);
    c.finite(&at(p, "jacking_m_per_rad"), s.jacking_m_per_rad);

    let f = &s.friction;
    let p = "steering.friction";
    if c.non_negative(&at(p, "coulomb_n"), f.coulomb_n) && c.finite(&at(p, "static_n"), f.static_n)
    {
        c.require(
            f.static_n >= f.coulomb_n,
            &at(p, "static_n"),
            format!("a number >= coulomb_n ({})", f.coulomb_n),
            f.static_n,
        );
    }
    c.positive(&at(p, "stribeck_velocity_mps"), f.stribeck_velocity_mps);
    c.positive(
        &at(p, "bristle_stiffness_n_per_m"),
        f.bristle_stiffness_n_per_m,
    );
    c.non_negative(
        &at(p, "bristle_damping_ns_per_m"),
        f.bristle_damping_ns_per_m,
    );
    c.positive(
        &at(p, "bristle_damping_velocity_mps"),
        f.bristle_damping_velocity_mps,
    );
    c.non_negative(&at(p, "viscous_ns_per_m"), f.viscous_ns_per_m);

    let col = &s.column;
    let p = "steering.column";
    c.positive(
        &at(p, "steering_wheel_inertia_kgm2"),
        col.steering_wheel_inertia_kgm2,
    );
    c.non_negative(&at(p, "friction_nm"), col.friction_nm);
    c.positive(
        &at(p, "friction_velocity_rad_s"),
        col.friction_velocity_rad_s,
    );
    c.non_negative(&at(p, "damping_nms_per_rad"), col.damping_nms_per_rad);
}

fn check_ecu(c: &mut Checker, e: &EcuParams) {
    c.non_negative("ecu.torque_sensor_filter_s", e.torque_sensor_filter_s);
    check_bst(c, &e.bst);

    let p = "ecu.compensator";
    c.non_negative(&at(p, "lead_time_s"), e.compensator.lead_time_s);
    c.non_negative(
        &at(p, "derivative_filter_s"),
        e.compensator.derivative_filter_s,
    );

    let r = &e.active_return;
    let p = "ecu.active_return";
    c.non_negative(&at(p, "gain"), r.gain);
    c.axis(&at(p, "speeds_kph"), &r.speeds_kph);
    c.same_len(
        &at(p, "stiffness_nm_per_deg"),
        r.stiffness_nm_per_deg.len(),
        "speeds_kph",
        r.speeds_kph.len(),
    );
    for (i, &k) in r.stiffness_nm_per_deg.iter().enumerate() {
        c.non_negative(&format!("{p}.stiffness_nm_per_deg[{i}]"), k);
    }
    c.non_negative(
        &at(p, "rate_damping_nms_per_rad"),
        r.rate_damping_nms_per_rad,
    );
    c.positive(&at(p, "fade_torque_nm"), r.fade_torque_nm);
    c.non_negative(&at(p, "max_torque_nm"), r.max_torque_nm);

    let d = &e.active_damping;
    let p = "ecu.active_damping";
    c.non_negative(&at(p, "gain"), d.gain);
    c.axis(&at(p, "speeds_kph"), &d.speeds_kph);
    c.same_len(
        &at(p, "damping_nms_per_rad"),
        d.damping_nms_per_rad.len(),
        "speeds_kph",
        d.speeds_kph.len(),
    );
    for (i, &k) in d.damping_nms_per_rad.iter().enumerate() {
        c.non_negative(&format!("{p}.damping_nms_per_rad[{i}]"), k);
    }
    c.positive(&at(p, "fade_torque_nm"), d.fade_torque_nm);

    let m = &e.motor;
    let p = "ecu.motor";
    c.positive(&at(p, "torque_limit_nm"), m.torque_limit_nm);
    if c.positive(&at(p, "base_speed_rad_s"), m.base_speed_rad_s)
        && c.finite(&at(p, "max_speed_rad_s"), m.max_speed_rad_s)
    {
        c.require(
            m.max_speed_rad_s > m.base_speed_rad_s,
            &at(p, "max_speed_rad_s"),
            format!("a number > base_speed_rad_s ({})", m.base_speed_rad_s),
            m.max_speed_rad_s,
        );
    }
    c.non_negative(&at(p, "time_constant_s"), m.time_constant_s);
    c.positive(
        &at(p, "torque_constant_nm_per_a"),
        m.torque_constant_nm_per_a,
    );
}

/// The form in use is checked strictly; the other form's numbers only need to be finite, so
/// a preset can carry both (the default does) and switch `form` without edits.
fn check_bst(c: &mut Checker, bst: &BstParams) {
    let p = "ecu.bst.curves";
    if bst.curves.is_empty() {
        c.push(p, "at least one BST curve", "an empty list");
        return;
    }
    c.non_negative("ecu.bst.gain", bst.gain);
    let speeds: Vec<f64> = bst.curves.iter().map(|k| k.speed_kph).collect();
    for (i, curve) in bst.curves.iter().enumerate() {
        let cp = format!("{p}[{i}]");
        let speed_path = at(&cp, "speed_kph");
        if c.non_negative(&speed_path, curve.speed_kph)
            && i > 0
            && speeds[i - 1].is_finite()
            && curve.speed_kph <= speeds[i - 1]
        {
            c.push(
                &speed_path,
                format!(
                    "curves sorted by strictly increasing speed_kph (greater than curves[{}].speed_kph = {})",
                    i - 1,
                    speeds[i - 1]
                ),
                curve.speed_kph.to_string(),
            );
        }
        match bst.form {
            BstForm::PowerLaw => {
                c.positive(&at(&cp, "a"), curve.a);
                c.require(
                    curve.b > 0.0 && curve.b < 1.0,
                    &at(&cp, "b"),
                    "a number in (0, 1)",
                    curve.b,
                );
                finite_all(c, &at(&cp, "swt_nm"), &curve.swt_nm);
                finite_all(c, &at(&cp, "assist_nm"), &curve.assist_nm);
            }
            BstForm::Table => {
                c.finite(&at(&cp, "a"), curve.a);
                c.finite(&at(&cp, "b"), curve.b);
                check_bst_table(c, &cp, curve);
            }
            BstForm::Boost => {
                c.non_negative(&at(&cp, "a"), curve.a);
                c.require(
                    curve.b >= 1.0 && curve.b.is_finite(),
                    &at(&cp, "b"),
                    "an exponent ≥ 1 (the boost law grows at least linearly)",
                    curve.b,
                );
                c.non_negative(&at(&cp, "t0_nm"), curve.t0_nm);
                finite_all(c, &at(&cp, "swt_nm"), &curve.swt_nm);
                finite_all(c, &at(&cp, "assist_nm"), &curve.assist_nm);
            }
        }
    }
}

fn finite_all(c: &mut Checker, path: &str, xs: &[f64]) {
    for (i, &x) in xs.iter().enumerate() {
        c.finite(&format!("{path}[{i}]"), x);
    }
}

fn check_bst_table(c: &mut Checker, cp: &str, curve: &BstCurve) {
    let swt_path = at(cp, "swt_nm");
    let assist_path = at(cp, "assist_nm");
    let swt = &curve.swt_nm;
    if swt.len() < 2 {
        c.push(
            &swt_path,
            "at least 2 points for form = table",
            format!("{} points", swt.len()),
        );
    }
    for (i, &x) in swt.iter().enumerate() {
        let pi = format!("{swt_path}[{i}]");
        if !c.finite(&pi, x) {
            continue;
        }
        if i == 0 && x != 0.0 {
            c.push(&pi, "0 (the table starts at zero torque)", x.to_string());
        }
        if i > 0 && swt[i - 1].is_finite() && x <= swt[i - 1] {
            c.push(
                &pi,
                format!(
                    "strictly increasing values (greater than swt_nm[{}] = {})",
                    i - 1,
                    swt[i - 1]
                ),
                x.to_string(),
            );
        }
    }
    if curve.assist_nm.len() != swt.len() {
        c.push(
            &assist_path,
            format!("as many values as swt_nm ({} values)", swt.len()),
            format!("{} values", curve.assist_nm.len()),
        );
    }
    let assist = &curve.assist_nm;
    for (i, &y) in assist.iter().enumerate() {
        let pi = format!("{assist_path}[{i}]");
        if !c.finite(&pi, y) {
            continue;
        }
        if i == 0 && y < 0.0 {
            c.push(&pi, "a number >= 0 (assist at zero torque)", y.to_string());
        }
        if i > 0 && assist[i - 1].is_finite() && y < assist[i - 1] {
            c.push(
                &pi,
                format!(
                    "non-decreasing values (at least assist_nm[{}] = {})",
                    i - 1,
                    assist[i - 1]
                ),
                y.to_string(),
            );
        }
    }
}

fn check_options(c: &mut Checker, o: &ModelOptions) {
    let p = "options";
    let step_ok = c.positive(&at(p, "step_s"), o.step_s);
    if step_ok {
        // The ECU runs at 1 kHz on the plant's clock.
        let ratio = 0.001 / o.step_s;
        c.require(
            ratio >= 1.0 - 1e-9 && (ratio - ratio.round()).abs() <= 1e-9,
            &at(p, "step_s"),
            "a step that divides 1 ms (0.001 / step_s an integer)",
            o.step_s,
        );
    }
    if c.positive(&at(p, "record_interval_s"), o.record_interval_s) {
        c.require(
            o.record_interval_s >= 0.001 - 1e-12,
            &at(p, "record_interval_s"),
            "at least 0.001 s",
            o.record_interval_s,
        );
        if step_ok {
            let ratio = o.record_interval_s / o.step_s;
            c.require(
                (ratio - ratio.round()).abs() <= 1e-9 * ratio.max(1.0),
                &at(p, "record_interval_s"),
                format!("a multiple of step_s ({})", o.step_s),
                o.record_interval_s,
            );
        }
    }
}

fn check_plan(c: &mut Checker, plan: &TestPlan) {
    let ramps: HashSet<&str> = plan
        .groups
        .iter()
        .filter(|g| matches!(g, CaseGroup::RampSteer(_)))
        .map(|g| g.id())
        .collect();
    let mut seen = HashSet::new();
    for (i, group) in plan.groups.iter().enumerate() {
        let p = format!("test_plan.groups[{i}]");
        let id = group.id();
        if id.trim().is_empty() {
            c.push(&at(&p, "id"), "a non-empty id", format!("{id:?}"));
        } else if !seen.insert(id) {
            c.push(
                &at(&p, "id"),
                "an id not used by another group",
                format!("{id:?} (used twice)"),
            );
        }
        let ramp_ref = |c: &mut Checker, key: &str, from: &str| {
            if !ramps.contains(from) {
                let mut known: Vec<&str> = ramps.iter().copied().collect();
                known.sort_unstable();
                c.push(
                    &at(&p, key),
                    format!("the id of a ramp_steer group ({})", known.join(", ")),
                    format!("{from:?}"),
                );
            }
        };
        match group {
            CaseGroup::RampSteer(s) => {
                c.positive(&at(&p, "speed_kph"), s.speed_kph);
                c.positive(&at(&p, "rate_dps"), s.rate_dps);
                c.positive(&at(&p, "stop_ay_g"), s.stop_ay_g);
                c.positive(&at(&p, "max_swa_deg"), s.max_swa_deg);
                c.non_negative(&at(&p, "settle_s"), s.settle_s);
                c.non_negative(&at(&p, "hold_s"), s.hold_s);
                if s.directions.is_empty() {
                    c.push(
                        &at(&p, "directions"),
                        "at least one of \"left\", \"right\"",
                        "an empty list",
                    );
                }
                let left = s
                    .directions
                    .iter()
                    .filter(|d| **d == Direction::Left)
                    .count();
                let right = s.directions.len() - left;
                if left > 1 || right > 1 {
                    c.push(
                        &at(&p, "directions"),
                        "each direction at most once (case ids would repeat)",
                        format!("{:?}", s.directions),
                    );
                }
            }
            CaseGroup::FrequencySweep(s) => {
                c.positive(&at(&p, "speed_kph"), s.speed_kph);
                if c.positive(&at(&p, "start_hz"), s.start_hz)
                    && c.finite(&at(&p, "end_hz"), s.end_hz)
                {
                    c.require(
                        s.end_hz > s.start_hz,
                        &at(&p, "end_hz"),
                        format!("a frequency > start_hz ({})", s.start_hz),
                        s.end_hz,
                    );
                }
                if c.positive(&at(&p, "sweep_s"), s.sweep_s)
                    && c.non_negative(&at(&p, "taper_s"), s.taper_s)
                {
                    c.require(
                        2.0 * s.taper_s <= s.sweep_s,
                        &at(&p, "taper_s"),
                        format!("at most half of sweep_s ({})", s.sweep_s),
                        s.taper_s,
                    );
                }
                c.non_negative(&at(&p, "settle_s"), s.settle_s);
                c.non_negative(&at(&p, "rest_s"), s.rest_s);
                check_amplitude(c, &at(&p, "amplitude"), &s.amplitude);
                ramp_ref(c, "amplitude.from", &s.amplitude.from);
            }
            CaseGroup::Weave(s) => {
                c.positive(&at(&p, "speed_kph"), s.speed_kph);
                c.positive(&at(&p, "freq_hz"), s.freq_hz);
                if s.cycles == 0 {
                    c.push(&at(&p, "cycles"), "at least 1 cycle", "0");
                }
                if s.fade_in_cycles > s.cycles {
                    c.push(
                        &at(&p, "fade_in_cycles"),
                        format!("at most cycles ({})", s.cycles),
                        s.fade_in_cycles.to_string(),
                    );
                }
                c.non_negative(&at(&p, "settle_s"), s.settle_s);
                check_amplitude(c, &at(&p, "amplitude"), &s.amplitude);
                ramp_ref(c, "amplitude.from", &s.amplitude.from);
            }
            CaseGroup::SineWithDwell(s) => {
                c.positive(&at(&p, "speed_kph"), s.speed_kph);
                c.positive(&at(&p, "freq_hz"), s.freq_hz);
                c.non_negative(&at(&p, "dwell_s"), s.dwell_s);
                if s.multipliers.is_empty() {
                    c.push(
                        &at(&p, "multipliers"),
                        "at least one multiplier",
                        "an empty list",
                    );
                }
                for (k, &m) in s.multipliers.iter().enumerate() {
                    let mp = format!("{p}.multipliers[{k}]");
                    if c.positive(&mp, m)
                        && k > 0
                        && s.multipliers[k - 1].is_finite()
                        && m <= s.multipliers[k - 1]
                    {
                        c.push(
                            &mp,
                            format!(
                                "strictly increasing multipliers (greater than {})",
                                s.multipliers[k - 1]
                            ),
                            m.to_string(),
                        );
                    }
                }
                c.positive(&at(&p, "stop_at_deg"), s.stop_at_deg);
                ramp_ref(c, "reference_from", &s.reference_from);
                c.non_negative(&at(&p, "settle_s"), s.settle_s);
                c.non_negative(&at(&p, "after_s"), s.after_s);
            }
        }
    }
}

fn check_amplitude(c: &mut Checker, p: &str, a: &AmplitudeSpec) {
    c.positive(&at(p, "target_ay_g"), a.target_ay_g);
    c.require(
        a.tolerance > 0.0 && a.tolerance < 1.0,
        &at(p, "tolerance"),
        "a relative error in (0, 1)",
        a.tolerance,
    );
}

// ---------------------------------------------------------------------------------------------
// Parameter access by path

/// One step of a parameter path.
#[derive(Debug, Clone, PartialEq)]
enum Step {
    Key(String),
    Index(usize),
}

/// Splits `ecu.bst.curves[5].a` into keys and indices.
fn parse_param_path(path: &str) -> Result<Vec<Step>, SetupError> {
    let bad = |why: &str| SetupError::Param {
        path: path.to_owned(),
        problem: format!(
            "malformed path ({why}); expected keys joined by '.' with optional [index], e.g. `ecu.bst.curves[5].a`"
        ),
    };
    let mut steps = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if key.is_empty() || key.contains(']') {
            return Err(bad("empty or malformed key"));
        }
        steps.push(Step::Key(key.to_owned()));
        while !rest.is_empty() {
            let Some(close) = rest.find(']') else {
                return Err(bad("unclosed '['"));
            };
            let digits = &rest[1..close];
            let index = digits
                .parse::<usize>()
                .map_err(|_| bad("index is not a non-negative integer"))?;
            steps.push(Step::Index(index));
            rest = &rest[close + 1..];
            if !rest.is_empty() && !rest.starts_with('[') {
                return Err(bad("text after ']'"));
            }
        }
    }
    Ok(steps)
}

fn describe(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "a list",
        Value::Object(_) => "an object",
    }
}

/// Follows the path in a JSON tree; the error names the first step that does not exist.
fn walk<'v>(root: &'v mut Value, path: &str, steps: &[Step]) -> Result<&'v mut Value, SetupError> {
    let mut here = root;
    let mut walked = String::new();
    for step in steps {
        let err = |problem: String| SetupError::Param {
            path: path.to_owned(),
            problem,
        };
        let place = if walked.is_empty() {
            "the setup".to_owned()
        } else {
            format!("`{walked}`")
        };
        here = match (step, here) {
            (Step::Key(k), Value::Object(map)) => {
                if !map.contains_key(k) {
                    let mut keys: Vec<&str> = map.keys().map(String::as_str).collect();
                    keys.sort_unstable();
                    return Err(err(format!(
                        "no field `{k}` in {place} (fields: {})",
                        keys.join(", ")
                    )));
                }
                match map.get_mut(k) {
                    Some(v) => v,
                    None => return Err(err(format!("no field `{k}` in {place}"))),
                }
            }
            (Step::Index(i), Value::Array(items)) => {
                let len = items.len();
                match items.get_mut(*i) {
                    Some(v) => v,
                    None => {
                        return Err(err(format!(
                            "index {i} out of range: {place} has {len} elements"
                        )));
                    }
                }
            }
            (Step::Key(k), other) => {
                return Err(err(format!(
                    "{place} is {}, not an object, so it has no field `{k}`",
                    describe(other)
                )));
            }
            (Step::Index(i), other) => {
                return Err(err(format!(
                    "{place} is {}, not a list, so it has no index [{i}]",
                    describe(other)
                )));
            }
        };
        match step {
            Step::Key(k) if walked.is_empty() => walked.push_str(k),
            Step::Key(k) => {
                walked.push('.');
                walked.push_str(k);
            }
            Step::Index(i) => walked.push_str(&format!("[{i}]")),
        }
    }
    Ok(here)
}

fn to_tree(setup: &Setup) -> Result<Value, SetupError> {
    serde_json::to_value(setup).map_err(|e| SetupError::Param {
        path: String::new(),
        problem: format!("the setup cannot be represented as JSON: {e}"),
    })
}

/// The number at a stable path, e.g. `ecu.bst.curves[5].a`, `tyres.front.coefficients.PKY1`.
pub fn get_param(setup: &Setup, path: &str) -> Result<f64, SetupError> {
    let steps = parse_param_path(path)?;
    let mut tree = to_tree(setup)?;
    let leaf = walk(&mut tree, path, &steps)?;
    match leaf {
        Value::Number(n) => n.as_f64().ok_or_else(|| SetupError::Param {
            path: path.to_owned(),
            problem: "the number cannot be read as f64".to_owned(),
        }),
        other => Err(SetupError::Param {
            path: path.to_owned(),
            problem: format!("not a number: it is {}", describe(other)),
        }),
    }
}

/// A copy of the setup with the number at `path` replaced, validated. Integer fields (e.g.
/// `cycles`) accept only whole non-negative values. The input setup must be valid: a NaN
/// elsewhere could not survive the round trip through JSON.
pub fn set_param(setup: &Setup, path: &str, value: f64) -> Result<Setup, SetupError> {
    let err = |problem: String| SetupError::Param {
        path: path.to_owned(),
        problem,
    };
    if !value.is_finite() {
        return Err(err(format!(
            "the new value must be a finite number, got {value}"
        )));
    }
    let steps = parse_param_path(path)?;
    validate(setup)?;
    let mut tree = to_tree(setup)?;
    let leaf = walk(&mut tree, path, &steps)?;
    let Value::Number(old) = leaf else {
        return Err(err(format!("not a number: it is {}", describe(leaf))));
    };
    let new = if old.is_u64() || old.is_i64() {
        // serde wrote an integer, so the field is an integer type.
        if value.fract() != 0.0 || value < 0.0 || value > u32::MAX as f64 {
            return Err(err(format!(
                "an integer field needs a whole number >= 0, got {value}"
            )));
        }
        serde_json::Number::from(value as u64)
    } else {
        serde_json::Number::from_f64(value).ok_or_else(|| err(format!("cannot store {value}")))?
    };
    *leaf = Value::Number(new);
    let edited: Setup = serde_json::from_value(tree)
        .map_err(|e| err(format!("the new value does not fit: {e}")))?;
    let problems = validation_problems(&edited);
    if problems.is_empty() {
        Ok(edited)
    } else {
        Err(SetupError::Invalid {
            file: format!("setup after setting `{path}` = {value}"),
            problems,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_default_preset_is_valid() {
        let setup = default_setup().unwrap();
        assert_eq!(setup.name, "MidSedan-1800");
        assert_eq!(setup.test_plan.nominal_case_count(), 46);
    }

    #[test]
    fn a_failure_after_the_temporary_write_keeps_the_old_file() {
        let dir = std::env::temp_dir().join(format!("epas-setup-hook-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let target = dir.join("p.json");
        fs::write(&target, "old contents").unwrap();
        let setup = default_setup().unwrap();
        let mut seen_tmp = None;
        let err = save_with_hook(&setup, &target, |tmp| {
            assert!(tmp.is_file(), "the temporary file exists before the rename");
            seen_tmp = Some(tmp.to_path_buf());
            Err(io::Error::other("simulated crash before rename"))
        })
        .unwrap_err();
        assert!(matches!(err, SetupError::Io { .. }), "{err}");
        assert!(err.to_string().contains("simulated crash"), "{err}");
        assert_eq!(fs::read_to_string(&target).unwrap(), "old contents");
        assert!(!seen_tmp.unwrap().exists(), "the temporary file is removed");
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn path_parsing() {
        assert_eq!(
            parse_param_path("ecu.bst.curves[5].a").unwrap(),
            vec![
                Step::Key("ecu".into()),
                Step::Key("bst".into()),
                Step::Key("curves".into()),
                Step::Index(5),
                Step::Key("a".into())
            ]
        );
        for bad in ["", "a..b", "a[", "a[x]", "a[1]b", "[1]", "a]"] {
            assert!(parse_param_path(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn integer_fields_take_whole_numbers_only() {
        let setup = default_setup().unwrap();
        let path = "test_plan.groups[10].cycles";
        assert_eq!(get_param(&setup, path).unwrap(), 6.0);
        assert!(set_param(&setup, path, 6.5).is_err());
        let edited = set_param(&setup, path, 8.0).unwrap();
        assert_eq!(get_param(&edited, path).unwrap(), 8.0);
    }
}
