//! Channel mapping of measured files: which logger channel feeds which of our channels, with
//! the scale and offset that bring it into our units (`swa_deg=SteerWhlAg*57.29578` for a
//! logger that records radians). Loggers name channels their own way; the metrics read only the
//! names of [`epas_core::sim::trace::ch`].

use std::collections::BTreeMap;

use super::MeasuredError;

/// The channels a mapping may feed: those every simulated run records.
pub const TARGETS: [&str; 17] = epas_core::sim::engine::CHANNELS;

/// One mapped channel: `target = source · scale + offset`.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelSpec {
    /// Our channel name (one of [`TARGETS`]).
    pub target: String,
    /// The channel's name in the measured file.
    pub source: String,
    pub scale: f64,
    pub offset: f64,
}

impl ChannelSpec {
    /// Parses `target=source`, `target=source*scale` or `target=source*scale+offset`
    /// (`-offset`). `origin` names where the text came from (`--channel`, a file) for errors.
    pub fn parse(text: &str, origin: &str) -> Result<Self, MeasuredError> {
        let bad = |why: String| MeasuredError::BadMapping {
            origin: origin.to_owned(),
            text: text.to_owned(),
            why,
        };
        let (target, rest) = text
            .split_once('=')
            .ok_or_else(|| bad("expected `target=source[*scale[+offset]]`".to_owned()))?;
        let target = target.trim();
        if !TARGETS.contains(&target) {
            return Err(bad(format!(
                "`{target}` is not a channel of ours; expected one of {}",
                TARGETS.join(", ")
            )));
        }
        let (source, scale, offset) = match rest.rsplit_once('*') {
            None => (rest.trim(), 1.0, 0.0),
            Some((source, factor)) => {
                let (scale, offset) = parse_factor(factor.trim()).ok_or_else(|| {
                    bad(format!(
                        "`{}` after `*` is not `scale` or `scale+offset` (finite numbers)",
                        factor.trim()
                    ))
                })?;
                (source.trim(), scale, offset)
            }
        };
        if source.is_empty() {
            return Err(bad("the source channel name is empty".to_owned()));
        }
        if scale == 0.0 {
            return Err(bad("a scale of 0 would erase the channel".to_owned()));
        }
        Ok(Self {
            target: target.to_owned(),
            source: source.to_owned(),
            scale,
            offset,
        })
    }
}

/// `2.5`, `2.5+0.1`, `2.5-0.1`, `1e-3+2` → (scale, offset), both finite.
fn parse_factor(text: &str) -> Option<(f64, f64)> {
    let finite = |s: &str| s.trim().parse::<f64>().ok().filter(|v| v.is_finite());
    if let Some(v) = finite(text) {
        return Some((v, 0.0));
    }
    // The offset's sign: the last `+`/`-` that is not the number's own sign or an exponent's.
    let bytes = text.as_bytes();
    let split = (1..bytes.len()).rev().find(|&i| {
        matches!(bytes[i], b'+' | b'-') && !matches!(bytes[i - 1], b'e' | b'E' | b'+' | b'-')
    })?;
    let scale = finite(&text[..split])?;
    let offset = finite(&text[split..].replacen('+', "", 1))?;
    Some((scale, offset))
}

/// How the channels of a measured file become ours.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ChannelMap {
    /// Explicit mappings; a target not listed is taken from a source of the same name, if any.
    specs: Vec<ChannelSpec>,
}

impl ChannelMap {
    /// The mapping of `--channel` options and an optional mapping file, the options last (they
    /// override the file's entry for the same target).
    pub fn new(specs: Vec<ChannelSpec>) -> Result<Self, MeasuredError> {
        let mut by_target: BTreeMap<String, ChannelSpec> = BTreeMap::new();
        for spec in specs {
            by_target.insert(spec.target.clone(), spec);
        }
        Ok(Self {
            specs: by_target.into_values().collect(),
        })
    }

    /// A mapping file: a JSON object `{"swa_deg": "SteerWhlAg*57.29578", …}` (the right-hand
    /// side of a `--channel` option per target).
    pub fn parse_file_text(text: &str, label: &str) -> Result<Vec<ChannelSpec>, MeasuredError> {
        let object: BTreeMap<String, String> =
            serde_json::from_str(text).map_err(|e| MeasuredError::BadMappingFile {
                path: label.to_owned(),
                why: format!(
                    "{e}; expected a JSON object of strings, e.g. {{\"swa_deg\": \"SteerWhlAg*57.29578\"}}"
                ),
            })?;
        object
            .iter()
            .map(|(target, rhs)| ChannelSpec::parse(&format!("{target}={rhs}"), label))
            .collect()
    }

    /// The explicit mappings.
    pub fn specs(&self) -> &[ChannelSpec] {
        &self.specs
    }

    /// Where `target` comes from: its explicit mapping, else a source of the same name.
    pub fn source_of(&self, target: &str) -> ChannelSpec {
        self.specs
            .iter()
            .find(|s| s.target == target)
            .cloned()
            .unwrap_or_else(|| ChannelSpec {
                target: target.to_owned(),
                source: target.to_owned(),
                scale: 1.0,
                offset: 0.0,
            })
    }

    /// True when `target` has an explicit mapping (so a missing source is an error, not an
    /// absent optional channel).
    pub fn is_explicit(&self, target: &str) -> bool {
        self.specs.iter().any(|s| s.target == target)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_parse_with_scale_and_offset() {
        let s = ChannelSpec::parse("swa_deg=SteerWhlAg*57.29578", "--channel").unwrap();
        assert_eq!(
            (s.source.as_str(), s.scale, s.offset),
            ("SteerWhlAg", 57.29578, 0.0)
        );
        let s = ChannelSpec::parse("swt_nm = Tq.Steer[0] * -1.5+0.25", "--channel").unwrap();
        assert_eq!(
            (s.source.as_str(), s.scale, s.offset),
            ("Tq.Steer[0]", -1.5, 0.25)
        );
        let s = ChannelSpec::parse("ay_g=AccY*0.101972-0.02", "f").unwrap();
        assert_eq!((s.scale, s.offset), (0.101972, -0.02));
        let s = ChannelSpec::parse("t_s=Time*1e-3", "f").unwrap();
        assert_eq!((s.scale, s.offset), (1e-3, 0.0));
        let s = ChannelSpec::parse("t_s=Time*1e-3+5", "f").unwrap();
        assert_eq!((s.scale, s.offset), (1e-3, 5.0));
        let s = ChannelSpec::parse("speed_kph=VehSpd", "f").unwrap();
        assert_eq!((s.scale, s.offset), (1.0, 0.0));
    }

    #[test]
    fn bad_specs_name_the_option_and_what_is_allowed() {
        for (text, fragment) in [
            ("swa_deg", "expected `target=source"),
            ("steer=SteerWhlAg", "not a channel of ours"),
            ("swa_deg=SteerWhlAg*abc", "is not `scale`"),
            ("swa_deg=SteerWhlAg*0", "scale of 0"),
            ("swa_deg=*2", "source channel name is empty"),
            ("swa_deg=SteerWhlAg*inf", "is not `scale`"),
        ] {
            let e = ChannelSpec::parse(text, "--channel")
                .unwrap_err()
                .to_string();
            assert!(
                e.contains("--channel") && e.contains(fragment),
                "{text}: {e}"
            );
        }
    }

    #[test]
    fn options_override_the_file_for_the_same_target() {
        let mut specs =
            ChannelMap::parse_file_text(r#"{"swa_deg": "A*2", "swt_nm": "B"}"#, "map.json")
                .unwrap();
        specs.push(ChannelSpec::parse("swa_deg=C*3", "--channel").unwrap());
        let map = ChannelMap::new(specs).unwrap();
        assert_eq!(map.source_of("swa_deg").source, "C");
        assert_eq!(map.source_of("swt_nm").source, "B");
        assert_eq!(map.source_of("ay_g").source, "ay_g");
        assert!(map.is_explicit("swt_nm") && !map.is_explicit("ay_g"));
        let e = ChannelMap::parse_file_text("[1]", "map.json").unwrap_err();
        assert!(e.to_string().contains("map.json"), "{e}");
    }
}
