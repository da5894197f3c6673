//! A recorded run: uniformly sampled, named channels with the unit in each name, as they appear
//! in the CSV. Metrics read only this, so they run unchanged on measured data. Also the time-axis
//! helpers (median step, linear interpolation) that the readers of measured data share.

use std::fmt::Write as _;
use std::path::Path;

/// Standard channel names (the CSV contract of docs/architecture.md §3, plus diagnostics).
pub mod ch {
    pub const T_S: &str = "t_s";
    pub const SWA_DEG: &str = "swa_deg";
    pub const SWT_NM: &str = "swt_nm";
    pub const AY_G: &str = "ay_g";
    pub const YAW_RATE_DPS: &str = "yaw_rate_dps";
    pub const SPEED_KPH: &str = "speed_kph";
    pub const ROLL_DEG: &str = "roll_deg";
    pub const SIDESLIP_DEG: &str = "sideslip_deg";
    pub const RACK_POS_MM: &str = "rack_pos_mm";
    pub const ASSIST_TORQUE_NM: &str = "assist_torque_nm";
    /// Torque at the steering-wheel rim (torsion bar + column), when the column is modelled.
    pub const RIM_TORQUE_NM: &str = "rim_torque_nm";
    pub const MOTOR_TORQUE_NM: &str = "motor_torque_nm";
    pub const MOTOR_SPEED_RAD_S: &str = "motor_speed_rad_s";
    pub const MOTOR_CURRENT_A: &str = "motor_current_a";
    pub const RACK_FORCE_N: &str = "rack_force_n";
    pub const LATERAL_POSITION_M: &str = "lateral_position_m";
    pub const ROAD_WHEEL_ANGLE_DEG: &str = "road_wheel_angle_deg";

    /// The columns every simulated trace and every measured CSV must have.
    pub const REQUIRED: [&str; 10] = [
        T_S,
        SWA_DEG,
        SWT_NM,
        AY_G,
        YAW_RATE_DPS,
        SPEED_KPH,
        ROLL_DEG,
        SIDESLIP_DEG,
        RACK_POS_MM,
        ASSIST_TORQUE_NM,
    ];
}

/// Why a CSV could not become a trace.
#[derive(Debug, thiserror::Error)]
pub enum CsvError {
    #[error("{path}: cannot read: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: the file is empty; expected a header row with the columns {expected}")]
    Empty { path: String, expected: String },
    #[error("{path}: missing column `{column}`; the header has: {found}")]
    MissingColumn {
        path: String,
        column: String,
        found: String,
    },
    #[error("{path}:{line}: column `{column}`: `{cell}` is not a number")]
    NotANumber {
        path: String,
        line: usize,
        column: String,
        cell: String,
    },
    #[error("{path}:{line}: expected {expected} cells, found {found}")]
    RowLength {
        path: String,
        line: usize,
        expected: usize,
        found: usize,
    },
    #[error("{path}: needs at least {min} rows of data, found {found}")]
    TooShort {
        path: String,
        min: usize,
        found: usize,
    },
    #[error("{path}: `t_s` must increase strictly; line {line} does not")]
    TimeNotIncreasing { path: String, line: usize },
}

/// One named channel.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    pub name: String,
    pub data: Vec<f64>,
}

/// Uniformly sampled channels of equal length. Channel `t_s` holds the time.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trace {
    channels: Vec<Channel>,
}

impl Trace {
    /// A trace with the given channel names, each pre-allocated for `capacity` samples.
    pub fn with_channels(names: &[&str], capacity: usize) -> Self {
        Self {
            channels: names
                .iter()
                .map(|n| Channel {
                    name: (*n).to_string(),
                    data: Vec::with_capacity(capacity),
                })
                .collect(),
        }
    }

    /// Builds a trace from whole columns (all the same length).
    pub fn from_columns(columns: Vec<(String, Vec<f64>)>) -> Self {
        Self {
            channels: columns
                .into_iter()
                .map(|(name, data)| Channel { name, data })
                .collect(),
        }
    }

    /// The samples of a channel, if present.
    pub fn get(&self, name: &str) -> Option<&[f64]> {
        self.channels
            .iter()
            .find(|c| c.name == name)
            .map(|c| c.data.as_slice())
    }

    /// Appends one sample to each channel in order, `values[k]` to channel k (no allocation
    /// while within capacity). Values beyond the channel count are ignored, so a recorder can
    /// hand its whole row to a trace that keeps a prefix of it.
    #[inline]
    pub fn push_row(&mut self, values: &[f64]) {
        for (c, v) in self.channels.iter_mut().zip(values) {
            c.data.push(*v);
        }
    }

    /// All channels, in order.
    pub fn channels(&self) -> &[Channel] {
        &self.channels
    }

    /// Number of samples (length of the first channel).
    pub fn len(&self) -> usize {
        self.channels.first().map_or(0, |c| c.data.len())
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Sample interval from the time channel (0 for fewer than two samples).
    pub fn dt_s(&self) -> f64 {
        match self.get(ch::T_S) {
            Some(t) if t.len() >= 2 => (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64,
            _ => 0.0,
        }
    }

    /// The CSV text: header row, then one row per sample.
    pub fn to_csv(&self) -> String {
        let mut out = String::with_capacity(self.len() * self.channels.len() * 12);
        let header: Vec<&str> = self.channels.iter().map(|c| c.name.as_str()).collect();
        out.push_str(&header.join(","));
        out.push('\n');
        for i in 0..self.len() {
            for (k, c) in self.channels.iter().enumerate() {
                if k > 0 {
                    out.push(',');
                }
                let v = c.data.get(i).copied().unwrap_or(f64::NAN);
                // Formatting into a String cannot fail.
                let _ = write!(out, "{v:.9}");
            }
            out.push('\n');
        }
        out
    }

    /// Parses CSV text (comma-separated, header row). `path` only labels errors.
    pub fn from_csv_str(text: &str, path: &str) -> Result<Self, CsvError> {
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let Some((_, header)) = lines.next() else {
            return Err(CsvError::Empty {
                path: path.to_string(),
                expected: ch::REQUIRED.join(", "),
            });
        };
        let names: Vec<String> = header.split(',').map(|s| s.trim().to_string()).collect();
        let mut columns: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
        for (idx, line) in lines {
            let cells: Vec<&str> = line.split(',').collect();
            if cells.len() != names.len() {
                return Err(CsvError::RowLength {
                    path: path.to_string(),
                    line: idx + 1,
                    expected: names.len(),
                    found: cells.len(),
                });
            }
            for (k, cell) in cells.iter().enumerate() {
                let cell = cell.trim();
                match cell.parse::<f64>() {
                    Ok(v) if v.is_finite() => columns[k].push(v),
                    _ => {
                        return Err(CsvError::NotANumber {
                            path: path.to_string(),
                            line: idx + 1,
                            column: names[k].clone(),
                            cell: cell.to_string(),
                        });
                    }
                }
            }
        }
        let trace = Self::from_columns(names.into_iter().zip(columns).collect());
        if let Some(t) = trace.get(ch::T_S) {
            for i in 1..t.len() {
                if t[i] <= t[i - 1] {
                    return Err(CsvError::TimeNotIncreasing {
                        path: path.to_string(),
                        line: i + 2,
                    });
                }
            }
        }
        Ok(trace)
    }

    /// Reads a CSV file and checks that the `required` columns are present.
    pub fn read_csv(path: &Path, required: &[&str]) -> Result<Self, CsvError> {
        let label = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| CsvError::Io {
            path: label.clone(),
            source,
        })?;
        let trace = Self::from_csv_str(&text, &label)?;
        trace.require(required, &label)?;
        Ok(trace)
    }

    /// Errors with the first of `required` that this trace lacks.
    pub fn require(&self, required: &[&str], label: &str) -> Result<(), CsvError> {
        for column in required {
            if self.get(column).is_none() {
                return Err(CsvError::MissingColumn {
                    path: label.to_string(),
                    column: (*column).to_string(),
                    found: self
                        .channels
                        .iter()
                        .map(|c| c.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", "),
                });
            }
        }
        Ok(())
    }
}

/// The median of the steps of a time axis (at least two samples): the nominal interval of a
/// record whose logger drops or repeats the odd sample.
pub fn median_step(t: &[f64]) -> f64 {
    let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    steps.sort_by(f64::total_cmp);
    steps[steps.len() / 2]
}

/// Linear interpolation of `(t, v)` at each of `grid`, which lies within `t`'s span and
/// increases (`t` increases strictly and has at least two samples).
pub fn interpolate_linear(t: &[f64], v: &[f64], grid: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(grid.len());
    let mut j = 0;
    for &x in grid {
        while j + 2 < t.len() && t[j + 1] < x {
            j += 1;
        }
        let (t0, t1) = (t[j], t[j + 1]);
        let w = ((x - t0) / (t1 - t0)).clamp(0.0, 1.0);
        out.push(v[j] + w * (v[j + 1] - v[j]));
    }
    out
}
