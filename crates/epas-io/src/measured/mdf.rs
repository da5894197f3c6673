//! ASAM MDF4 (`.mf4`) reading and writing through the `mf4-rs` crate: the signals of a measured
//! file, each on its group's master (time) channel, and a simulated trace written as one channel
//! group with `t_s` as its master, so runs open in the measurement tools tuners already use.

use std::path::Path;

use mf4_rs::api::mdf::MDF;
use mf4_rs::blocks::common::DataType;
use mf4_rs::blocks::text_block::TextBlock;
use mf4_rs::writer::MdfWriter;

use super::{MeasuredError, Signal};
use epas_core::setup::limits::MAX_TRACE_BYTES;
use epas_core::sim::trace::{Trace, ch};

/// Offset of the unit link in a CN block (MDF 4.1 §6.10: after the header and six links).
const CN_UNIT_LINK_OFFSET: u64 = 72;

fn path_text(path: &Path, label: &str) -> Result<String, MeasuredError> {
    path.to_str()
        .map(str::to_owned)
        .ok_or_else(|| MeasuredError::Mdf {
            path: label.to_owned(),
            why: "the path is not valid UTF-8".to_owned(),
        })
}

/// What the crate's error means for a user, with the fix where there is one.
fn explain(e: mf4_rs::error::MdfError) -> String {
    let text = e.to_string();
    if text.contains("##DZ") {
        format!(
            "{text}: compressed (DZ) data blocks are not supported; save the file uncompressed \
             (e.g. asammdf `save(..., compression=0)`)"
        )
    } else {
        text
    }
}

/// Every numeric channel of every group that has a master channel, on that master's time.
pub fn read_signals(path: &Path) -> Result<Vec<Signal>, MeasuredError> {
    let label = path.display().to_string();
    let err = |why: String| MeasuredError::Mdf {
        path: label.clone(),
        why,
    };
    if !path.is_file() {
        return Err(err("no such file".to_owned()));
    }
    let mdf = MDF::from_file(&path_text(path, &label)?).map_err(|e| err(explain(e)))?;
    let file_bytes = std::fs::metadata(path).map_or(0, |m| m.len());
    // The reader sizes its sample buffers from each group's record count before it reads
    // any data, so a corrupt count (2⁴⁰ records in a 150 kB file) would abort the process on
    // the allocation. No group can hold more records than the file has bytes for.
    for (index, group) in mdf.channel_groups().iter().enumerate() {
        let cg = &group.raw_channel_group().block;
        let record_bytes = u64::from(group.raw_data_group().block.record_id_len)
            + u64::from(cg.samples_byte_nr)
            + u64::from(cg.invalidation_bytes_nr);
        let claimed = cg.cycles_nr.saturating_mul(record_bytes.max(1));
        if claimed > file_bytes || claimed > MAX_TRACE_BYTES {
            let name = group
                .name()
                .ok()
                .flatten()
                .map_or(String::new(), |n| format!(" `{n}`"));
            return Err(err(format!(
                "channel group {}{name} claims {} records of {record_bytes} bytes ({claimed} \
                 bytes), more than the file's {file_bytes} bytes: the file is corrupt or \
                 truncated",
                index + 1,
                cg.cycles_nr
            )));
        }
    }
    let mut signals = Vec::new();
    let mut unmastered = Vec::new();
    for group in mdf.channel_groups() {
        let Some(master) = group.master_channel() else {
            for c in group.channels() {
                unmastered.push(c.name().ok().flatten().unwrap_or_default());
            }
            continue;
        };
        let t_s = master.values_as_f64().map_err(|e| err(explain(e)))?;
        for channel in group.channels() {
            let name = channel.name().map_err(|e| err(explain(e)))?;
            let Some(name) = name else { continue };
            if matches!(channel.block().channel_type, 2 | 3) {
                continue;
            }
            let values = channel.values_as_f64().map_err(|e| err(explain(e)))?;
            if values.len() != t_s.len() {
                return Err(err(format!(
                    "channel `{name}` has {} samples and its master {}",
                    values.len(),
                    t_s.len()
                )));
            }
            signals.push(Signal {
                name,
                unit: channel.unit().map_err(|e| err(explain(e)))?,
                t_s: t_s.clone(),
                values,
            });
        }
    }
    if signals.is_empty() {
        let why = if unmastered.is_empty() {
            "no channels".to_owned()
        } else {
            format!(
                "no channel group has a master (time) channel; channels without time: {}",
                unmastered.join(", ")
            )
        };
        return Err(err(why));
    }
    Ok(signals)
}

/// The unit a channel name carries (`swa_deg` → `deg`), for the MDF unit field.
fn unit_of(name: &str) -> &'static str {
    const SUFFIXES: [(&str, &str); 12] = [
        ("_rad_s", "rad/s"),
        ("_dps", "deg/s"),
        ("_kph", "km/h"),
        ("_deg", "deg"),
        ("_nm", "N m"),
        ("_mm", "mm"),
        ("_g", "g"),
        ("_n", "N"),
        ("_a", "A"),
        ("_m", "m"),
        ("_s", "s"),
        ("_kn", "kN"),
    ];
    SUFFIXES
        .iter()
        .find(|(suffix, _)| name.ends_with(suffix))
        .map_or("", |(_, unit)| unit)
}

/// Writes `trace` as MDF4: one channel group, `t_s` its master, every channel as a 64-bit
/// float with its unit. Written to a temporary file in the same folder and renamed, so a kill
/// leaves the old file or the new one.
pub fn write_trace(trace: &Trace, path: &Path) -> Result<(), MeasuredError> {
    let label = path.display().to_string();
    let err = |why: String| MeasuredError::MdfWrite {
        path: label.clone(),
        why,
    };
    // The MDF writer opens the temporary path itself.
    epas_core::setup::atomic::write_atomic_with(
        path,
        |_, tmp| write_to(trace, tmp).map_err(std::io::Error::other),
        |_| Ok(()),
    )
    .map_err(|e| err(e.to_string()))
}

fn write_to(trace: &Trace, tmp: &Path) -> Result<(), String> {
    let tmp_text = tmp.to_str().ok_or("the path is not valid UTF-8")?;
    let channels = trace.channels();
    let time_index = channels
        .iter()
        .position(|c| c.name == ch::T_S)
        .ok_or("the trace has no `t_s` channel")?;
    // The master first, as readers expect.
    let mut order: Vec<usize> = vec![time_index];
    order.extend((0..channels.len()).filter(|&i| i != time_index));
    let e = |e: mf4_rs::error::MdfError| e.to_string();
    let mut writer = MdfWriter::new(tmp_text).map_err(e)?;
    writer.init_mdf_file().map_err(e)?;
    let cg = writer.add_channel_group(None, |_| {}).map_err(e)?;
    let mut previous: Option<String> = None;
    for &i in &order {
        let name = channels[i].name.clone();
        let cn = writer
            .add_channel(&cg, previous.as_deref(), |c| {
                c.data_type = DataType::FloatLE;
                c.bit_count = 64;
                c.name = Some(name.clone());
            })
            .map_err(e)?;
        let unit = unit_of(&name);
        if !unit.is_empty() {
            let tx_id = format!("tx_unit_{cn}");
            let bytes = TextBlock::new(unit).to_bytes().map_err(e)?;
            writer.write_block_with_id(&bytes, &tx_id).map_err(e)?;
            writer
                .update_block_link(&cn, CN_UNIT_LINK_OFFSET, &tx_id)
                .map_err(e)?;
        }
        if i == time_index {
            writer.set_time_channel(&cn).map_err(e)?;
        }
        previous = Some(cn);
    }
    let columns: Vec<&[f64]> = order.iter().map(|&i| channels[i].data.as_slice()).collect();
    writer.start_data_block_for_cg(&cg, 0).map_err(e)?;
    writer.write_columns_f64(&cg, &columns).map_err(e)?;
    writer.finish_data_block(&cg).map_err(e)?;
    writer.finalize().map_err(e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_written_trace_reads_back_bit_for_bit_with_units() {
        let n = 500;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.001).collect();
        let swa: Vec<f64> = t.iter().map(|x| 30.0 * (1.3 * x).sin()).collect();
        let swt: Vec<f64> = t.iter().map(|x| 2.0 * (1.3 * x).cos() + 1e-17).collect();
        let trace = Trace::from_columns(vec![
            ("t_s".into(), t.clone()),
            ("swa_deg".into(), swa.clone()),
            ("swt_nm".into(), swt.clone()),
        ]);
        let dir = std::env::temp_dir().join(format!("epas-mdf-unit-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("run.mf4");
        write_trace(&trace, &path).unwrap();
        let signals = read_signals(&path).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        let names: Vec<&str> = signals.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(names, ["swa_deg", "swt_nm"]);
        assert_eq!(signals[0].t_s, t);
        assert_eq!(signals[0].values, swa);
        assert_eq!(signals[1].values, swt);
        assert_eq!(signals[0].unit.as_deref(), Some("deg"));
        assert_eq!(signals[1].unit.as_deref(), Some("N m"));
    }

    #[test]
    fn not_an_mdf_file_is_an_error_naming_it() {
        let dir = std::env::temp_dir().join(format!("epas-mdf-bad-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("bad.mf4");
        std::fs::write(&path, b"t_s,swa_deg\n0,1\n").unwrap();
        let e = read_signals(&path).unwrap_err().to_string();
        let missing = read_signals(&dir.join("none.mf4")).unwrap_err().to_string();
        std::fs::remove_dir_all(&dir).unwrap();
        assert!(
            e.contains("bad.mf4") && e.contains("cannot read as MDF4"),
            "{e}"
        );
        assert!(missing.contains("no such file"), "{missing}");
    }
}
