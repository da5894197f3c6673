//! The DCM syntax against hand-written files: round trips, leniency, and the line of every
//! error.

use super::*;
use crate::calibration::CalibrationError;

fn parse(text: &str) -> Result<DcmFile, CalibrationError> {
    parse_dcm(text.as_bytes(), "t.dcm")
}

fn err(text: &str) -> String {
    parse(text).unwrap_err().to_string()
}

fn sample() -> DcmFile {
    DcmFile {
        comments: vec!["written by a test".into()],
        functions: vec![Function {
            name: "F".into(),
            version: String::new(),
            long_name: "a function".into(),
        }],
        blocks: vec![
            Block {
                name: "G_C".into(),
                long_name: "a gain".into(),
                functions: vec!["F".into()],
                unit_x: None,
                unit_y: None,
                unit_w: Some(Unit::new("-")),
                values: Values::Scalar(0.1 + 0.2),
                line: 0,
                text_line: None,
            },
            Block {
                name: "M_MAP".into(),
                long_name: "a map".into(),
                functions: vec!["F".into()],
                unit_x: Some(Unit::new("Nm")),
                unit_y: Some(Unit::new("km/h")),
                unit_w: Some(Unit::new("Nm")),
                values: Values::Map {
                    x: (0..8).map(|i| f64::from(i) / 3.0).collect(),
                    y: vec![0.0, 1e-7],
                    w: vec![
                        vec![1.0 / 7.0; 8],
                        vec![-0.0, 1e300, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0],
                    ],
                },
                line: 0,
                text_line: None,
            },
        ],
        notes: Vec::new(),
    }
}

#[test]
fn written_values_read_back_bit_for_bit() {
    let file = sample();
    let text = write_dcm(&file);
    assert!(text.is_ascii());
    let back = parse(&text).unwrap();
    assert_eq!(back.functions, file.functions);
    assert_eq!(back.comments, file.comments);
    for (a, b) in back.blocks.iter().zip(&file.blocks) {
        assert_eq!(a.values, b.values);
        assert_eq!(a.name, b.name);
        assert_eq!(a.long_name, b.long_name);
        assert_eq!(
            a.unit_w.as_ref().map(|u| &u.text),
            b.unit_w.as_ref().map(|u| &u.text)
        );
    }
    // 8 X values wrap onto two ST/X lines.
    assert_eq!(text.matches("ST/X").count(), 2, "{text}");
}

#[test]
fn latin1_crlf_comments_and_wrapped_values() {
    let mut bytes = b"! comment\r\n* another\r\nKENNLINIE C 3\r\n  . a dot comment\r\n".to_vec();
    bytes.extend(b"  EINHEIT_X \"\xB0\"\r\n  FUNKTION \"F1\" F2\r\n  ST/X 1\r\n  ST/X 2 3\r\n");
    bytes.extend(b"  WERT 4 5\r\n\r\n  WERT 6\r\n  DISPLAYNAME c\r\n  VAR v=1\r\nEND\r\n");
    let f = parse_dcm(&bytes, "l.dcm").unwrap();
    let b = &f.blocks[0];
    assert_eq!(b.unit_x.as_ref().unwrap().text, "°");
    assert_eq!(b.unit_x.as_ref().unwrap().line, 5);
    assert_eq!(b.functions, ["F1", "F2"]);
    assert_eq!(
        b.values,
        Values::Curve {
            x: vec![1.0, 2.0, 3.0],
            w: vec![4.0, 5.0, 6.0]
        }
    );
    assert_eq!(f.comments, ["comment", "another"]);
}

#[test]
fn sizes_numbers_and_ends_are_checked_with_the_line() {
    let e = err("KENNLINIE C 3\n ST/X 1 2 3\n WERT 1 2\nEND\n");
    assert!(
        e.starts_with(
            "t.dcm: line 3: KENNLINIE C: expected 3 WERT values as declared at line 1, found 2"
        ),
        "{e}"
    );
    let e = err("KENNFELD M 2 2\n ST/X 1 2\n ST/Y 0\n WERT 1 2\n ST/Y 1\n WERT 1\nEND\n");
    assert!(
        e.contains("line 5: KENNFELD M: expected 2 WERT values in the row ST/Y 1"),
        "{e}"
    );
    let e = err("KENNFELD M 2 2\n ST/X 1 2\n ST/Y 0\n WERT 1 2\nEND\n");
    assert!(
        e.contains("line 5: KENNFELD M: expected 2 rows (ST/Y) as declared at line 1, found 1"),
        "{e}"
    );
    let e = err("FESTWERT G\n WERT 1,5\nEND\n");
    assert!(
        e.contains("line 2: expected a finite number after `WERT` in FESTWERT G, found `1,5`"),
        "{e}"
    );
    let e = err("FESTWERT G\n WERT nan\nEND\n");
    assert!(e.contains("found `nan`"), "{e}");
    let e = err("FESTWERT G\n WERT 1\nKENNLINIE C 1\n ST/X 1\n WERT 1\nEND\n");
    assert!(
        e.contains("line 3: expected `END` of FESTWERT G (line 1), found `KENNLINIE`"),
        "{e}"
    );
    let e = err("FESTWERT G\n WERT 1\n");
    assert!(
        e.contains("line 2: expected `END` of FESTWERT G (line 1), found the end of the file"),
        "{e}"
    );
    let e = err("KENNFELD M 2\nEND\n");
    assert!(e.contains("line 1: expected `KENNFELD NAME NX NY`"), "{e}");
    let e = err("KONSERVIERUNG_FORMAT 1.0\n");
    assert!(
        e.contains("line 1: expected `KONSERVIERUNG_FORMAT 2.0`"),
        "{e}"
    );
    let e = err("{\"format\": 1}\n");
    assert!(e.contains("line 1: expected a DCM block"), "{e}");
    let e = err("KENNFELD M 1 1\n ST/X 1\n WERT 1\nEND\n");
    assert!(
        e.contains("line 3: expected `ST/Y` before the first `WERT`"),
        "{e}"
    );
}

#[test]
fn other_block_types_are_skipped_with_a_note() {
    let text = "KONSERVIERUNG_FORMAT 2.0\nMODULKOPF x y\nFESTWERTEBLOCK B 2 @ 2\n WERT 1 2\n WERT 3 4\nEND\n\
                GRUPPENKENNFELD GM 1 1\n*SSTX D\n ST/X 1\n ST/Y 1\n WERT 1\nEND\nFESTWERT G\n TEXT \"on\"\nEND\n";
    let f = parse(text).unwrap();
    let notes: Vec<usize> = f.notes.iter().map(|n| n.line).collect();
    assert_eq!(notes, [2, 3, 7]);
    assert!(f.notes[1].text.contains("FESTWERTEBLOCK B skipped"));
    assert_eq!(f.blocks[0].values, Values::Text("on".into()));
    let e = err("GRUPPENKENNFELD GM 1 1\n ST/X 1\n");
    assert!(
        e.contains("expected `END` of GRUPPENKENNFELD GM (line 1)"),
        "{e}"
    );
}
