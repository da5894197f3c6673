//! JSON mutation's tree: it keeps key order, duplicate keys and the text of every number, so
//! a mutation can write what serde_json::Value cannot (1e400, -0, `NaN`, a key twice), and
//! the walks that pick a random node of it.

use super::rng::Rng;

#[derive(Debug, Clone)]
pub enum J {
    /// A number or literal (or any raw text put in by a mutation).
    Raw(String),
    /// A string, its inner text as written (escapes kept).
    Str(String),
    Arr(Vec<J>),
    /// Keys as written inside their quotes.
    Obj(Vec<(String, J)>),
}

/// Parses well-formed JSON (only the repository's own files) into a [`J`] tree.
pub fn parse_tree(text: &str) -> J {
    fn skip(b: &[u8], i: &mut usize) {
        while *i < b.len() && b[*i].is_ascii_whitespace() {
            *i += 1;
        }
    }
    fn string(s: &str, i: &mut usize) -> String {
        let b = s.as_bytes();
        let start = *i + 1;
        let mut k = start;
        while b[k] != b'"' {
            k += if b[k] == b'\\' { 2 } else { 1 };
        }
        *i = k + 1;
        s[start..k].to_owned()
    }
    fn value(s: &str, i: &mut usize) -> J {
        let b = s.as_bytes();
        skip(b, i);
        match b[*i] {
            b'{' => {
                *i += 1;
                let mut v = Vec::new();
                loop {
                    skip(b, i);
                    if b[*i] == b'}' {
                        *i += 1;
                        return J::Obj(v);
                    }
                    if b[*i] == b',' {
                        *i += 1;
                        skip(b, i);
                    }
                    let key = string(s, i);
                    skip(b, i);
                    *i += 1; // ':'
                    let val = value(s, i);
                    v.push((key, val));
                    skip(b, i);
                    if b[*i] == b',' {
                        *i += 1;
                    }
                }
            }
            b'[' => {
                *i += 1;
                let mut v = Vec::new();
                loop {
                    skip(b, i);
                    if b[*i] == b']' {
                        *i += 1;
                        return J::Arr(v);
                    }
                    v.push(value(s, i));
                    skip(b, i);
                    if b[*i] == b',' {
                        *i += 1;
                    }
                }
            }
            b'"' => J::Str(string(s, i)),
            _ => {
                let start = *i;
                while *i < b.len() && !b",]} \n\r\t".contains(&b[*i]) {
                    *i += 1;
                }
                J::Raw(s[start..*i].to_owned())
            }
        }
    }
    let mut i = 0;
    value(text, &mut i)
}

/// The tree as JSON text, pretty or compact.
pub fn write_tree(j: &J, pretty: bool) -> String {
    fn go(j: &J, out: &mut String, pretty: bool, depth: usize) {
        let nl = |out: &mut String, d: usize| {
            if pretty {
                out.push('\n');
                for _ in 0..d {
                    out.push_str("  ");
                }
            }
        };
        match j {
            J::Raw(r) => out.push_str(r),
            J::Str(s) => {
                out.push('"');
                out.push_str(s);
                out.push('"');
            }
            J::Arr(v) => {
                out.push('[');
                for (k, x) in v.iter().enumerate() {
                    if k > 0 {
                        out.push(',');
                    }
                    nl(out, depth + 1);
                    go(x, out, pretty, depth + 1);
                }
                if !v.is_empty() {
                    nl(out, depth);
                }
                out.push(']');
            }
            J::Obj(v) => {
                out.push('{');
                for (k, (key, x)) in v.iter().enumerate() {
                    if k > 0 {
                        out.push(',');
                    }
                    nl(out, depth + 1);
                    out.push('"');
                    out.push_str(key);
                    out.push_str(if pretty { "\": " } else { "\":" });
                    go(x, out, pretty, depth + 1);
                }
                if !v.is_empty() {
                    nl(out, depth);
                }
                out.push('}');
            }
        }
    }
    let mut out = String::new();
    go(j, &mut out, pretty, 0);
    out
}

fn children(j: &J) -> usize {
    match j {
        J::Arr(v) => v.len(),
        J::Obj(v) => v.len(),
        _ => 0,
    }
}

/// A random node: from the root, stop with probability `stop` at each container.
pub(super) fn descend<'a>(mut cur: &'a mut J, rng: &mut Rng, stop: f64) -> &'a mut J {
    loop {
        let n = children(cur);
        if n == 0 || rng.chance(stop) {
            return cur;
        }
        let i = rng.below(n);
        cur = match cur {
            J::Arr(v) => &mut v[i],
            J::Obj(v) => &mut v[i].1,
            _ => return cur,
        };
    }
}

/// A random container (object or array) with at least one element.
pub(super) fn descend_container<'a>(mut cur: &'a mut J, rng: &mut Rng, stop: f64) -> &'a mut J {
    loop {
        let n = children(cur);
        let i = rng.below(n.max(1));
        let child_is_container = match &*cur {
            J::Arr(v) => v.get(i).is_some_and(|c| children(c) > 0),
            J::Obj(v) => v.get(i).is_some_and(|c| children(&c.1) > 0),
            _ => false,
        };
        if !child_is_container || rng.chance(stop) {
            return cur;
        }
        cur = match cur {
            J::Arr(v) => &mut v[i],
            J::Obj(v) => &mut v[i].1,
            _ => return cur,
        };
    }
}
