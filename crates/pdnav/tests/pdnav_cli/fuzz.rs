//! Fuzzing on stable Rust (issue 15): every loader (with format detection), the TUM reader, the
//! run configuration and the model-folder loader, fed inputs mutated from small valid seeds at
//! the level of their formats, called as library functions so that a case costs microseconds to
//! milliseconds.
//!
//! A target is a seed (files in a folder: cut-down copies of pdnav-data's fixtures, or files made
//! here) and the call that reads it. A case applies one to four mutations to the seed, each drawn
//! from a generator seeded by (`PDNAV_FUZZ_SEED`, target, case, mutation), so that a case replays
//! exactly and shrinks by dropping mutations: lines and fields of CSV and TUM text (dropped,
//! duplicated, swapped, unsorted, truncated; numbers made NaN, infinite, huge, negative, empty or
//! garbage; delimiters, byte-order marks, bytes that are not UTF-8, headers renamed or dropped),
//! keys and values of JSON and TOML, `.npy` headers and values, safetensors headers and bytes,
//! zip entries, and raw bytes of any file. A case passes when the call neither panics nor fails
//! with an error that names no file of its input, and what it returns is valid.
//!
//! `PDNAV_FUZZ_CASES` sets the cases of every target (by default each has its own few hundred
//! to few thousand, under 20 s for all) and `PDNAV_FUZZ_SEED` the seed (0):
//! `PDNAV_FUZZ_CASES=1000000 cargo test --release -p pdnav --test pdnav_cli fuzz -- --nocapture --test-threads 1`.
//! Without `--release` the (optimised) test profile keeps overflow checks, which caught every
//! panic found so far; docs/BENCHMARKS.md records a long run.
//! A finding is shrunk, its files are kept under `target/tmp/fuzz/<target>/` and the test fails
//! describing its mutations; each one found is a regression test (at the end of this module, or
//! beside its fix).

use std::cell::{Cell, RefCell};
use std::io::{Cursor, Write as _};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::Instant;

use pdnav_data::loaders::{advio, detect, load, Format, LoadOptions};
use pdnav_data::OrientationSource;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use serde_json::{json, Value};
use sha2::{Digest, Sha256};

/// A file of a target's input: its path in the case's folder and its content.
type SeedFile = (PathBuf, Content);

/// A file of a seed, at the level its mutations work on.
#[derive(Clone, PartialEq)]
enum Content {
    /// Lines of fields split by `sep` (CSV, TUM, TOML or JSON text, a digest line).
    Text { bytes: Vec<u8>, sep: u8 },
    /// JSON, or TOML when `toml`, mutated as a tree of keys and values.
    Tree { value: Value, toml: bool },
    /// A float64 `.npy` array of `cols` columns; `header` replaces the one its shape implies.
    Npy {
        values: Vec<f64>,
        cols: usize,
        header: Option<String>,
        version: u8,
    },
    /// A safetensors file: its JSON header, its data, and a header length that may lie.
    Safetensors {
        header: Value,
        data: Vec<u8>,
        length: Option<u64>,
    },
    /// A zip archive of named files.
    Zip {
        entries: Vec<(String, Content)>,
        deflate: bool,
    },
    /// Bytes mutated as such (HDF5, or any file once a raw mutation hit it).
    Bytes(Vec<u8>),
    /// A file removed.
    Absent,
}

/// The mutation generator of one case step.
struct Gen(StdRng);

impl Gen {
    fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            self.0.random_range(0..n)
        }
    }

    /// An index below `n`, half of the time among the first `head` (file headers, first rows).
    fn position(&mut self, n: usize, head: usize) -> usize {
        if self.chance(0.5) {
            self.below(n.min(head))
        } else {
            self.below(n)
        }
    }

    fn chance(&mut self, p: f64) -> bool {
        self.0.random_bool(p)
    }

    fn pick<T: Clone>(&mut self, items: &[T]) -> T {
        items[self.below(items.len())].clone()
    }
}

/// Field values that break parsers: missing, not finite, huge, tiny, negative, not numbers,
/// locale and Unicode lookalikes.
#[rustfmt::skip]
const FIELDS: &[&str] = &[
    "", "nan", "NaN", "inf", "-inf", "+Infinity", "1e308", "-1e308", "1e309", "4.9e-324", "0",
    "-0", "-1", "1e19", "-9.3e18", "18446744073709551616", "9007199254740993",
    "123456789012345678901234567890", "0x1F", "1,5", "1.5.5", "--1", "abc", "\"\"", "\"1\"", " ",
    "1e", ".", "true", "null", "\u{a0}1", "\u{661}", "1\u{200b}", "\u{feff}0",
];

/// Factors a number is scaled by: units off by 10³ or 10⁹, sign flipped.
const FACTORS: &[f64] = &[-1.0, 0.0, 1e-9, 1e-3, 1.001, 1e3, 1e9, 1e300];

/// Floats for binary values.
#[rustfmt::skip]
const FLOATS: &[f64] = &[
    f64::NAN, f64::INFINITY, f64::NEG_INFINITY, f64::MAX, -f64::MAX, f64::MIN_POSITIVE, 5e-324,
    0.0, -0.0, 1e19,
];

/// JSON and TOML values of other types and magnitudes (TOML has no null, and integers of i64).
#[rustfmt::skip]
fn tree_values(toml: bool) -> Vec<Value> {
    let mut values = vec![
        json!(true), json!(0), json!(-1), json!(1), json!(3), json!(1_000_000_000_000u64),
        json!(i64::MAX), json!(i64::MIN), json!(1e300), json!(-1e300), json!(-0.5), json!(1e-300),
        json!(""), json!("x"), json!("none"), json!("../nowhere"), json!("a".repeat(300)),
        json!([]), json!({}), json!([0]), json!([1e300, -1e300, 0]), json!({"kind": "x"}),
    ];
    if !toml {
        values.extend([json!(null), json!(u64::MAX)]);
    }
    values
}

impl Content {
    fn csv(bytes: Vec<u8>) -> Content {
        Content::Text { bytes, sep: b',' }
    }

    fn json(bytes: &[u8]) -> Content {
        Content::Tree {
            value: serde_json::from_slice(bytes).expect("seed JSON"),
            toml: false,
        }
    }

    /// The file's bytes (`None`: no file).
    fn bytes(&self) -> Option<Vec<u8>> {
        Some(match self {
            Content::Text { bytes, .. } | Content::Bytes(bytes) => bytes.clone(),
            Content::Tree { value, toml: false } => {
                serde_json::to_vec_pretty(value).unwrap_or_default()
            }
            // A tree TOML cannot hold (null in a table, a top-level array) is an empty file.
            Content::Tree { value, toml: true } => {
                toml::to_string(value).unwrap_or_default().into_bytes()
            }
            Content::Npy {
                values,
                cols,
                header,
                version,
            } => npy_bytes(values, *cols, header.as_deref(), *version),
            Content::Safetensors {
                header,
                data,
                length,
            } => {
                let text = serde_json::to_vec(header).unwrap_or_default();
                let mut bytes = length.unwrap_or(text.len() as u64).to_le_bytes().to_vec();
                bytes.extend(text);
                bytes.extend(data);
                bytes
            }
            Content::Zip { entries, deflate } => zip_bytes(entries, *deflate),
            Content::Absent => return None,
        })
    }

    /// Applies one mutation; returns what it did.
    fn mutate(&mut self, g: &mut Gen) -> String {
        if g.chance(0.03) {
            *self = Content::Absent;
            return "file removed".into();
        }
        if matches!(self, Content::Bytes(_) | Content::Absent) || g.chance(0.15) {
            let mut bytes = self.bytes().unwrap_or_default();
            let what = mutate_bytes(&mut bytes, g);
            *self = Content::Bytes(bytes);
            return what;
        }
        match self {
            Content::Text { bytes, sep } => mutate_text(bytes, *sep, g),
            Content::Tree { value, toml } => {
                if g.chance(0.2) {
                    // Line-level mutations of the text, which then stays text.
                    let toml = *toml;
                    let bytes = self.bytes().unwrap_or_default();
                    let sep = if toml { b'=' } else { b':' };
                    *self = Content::Text { bytes, sep };
                    return self.mutate(g);
                }
                mutate_tree(value, *toml, g)
            }
            Content::Npy {
                values,
                cols,
                header,
                version,
            } => mutate_npy(values, *cols, header, version, g),
            Content::Safetensors {
                header,
                data,
                length,
            } => mutate_safetensors(header, data, length, g),
            Content::Zip { entries, deflate } => mutate_zip(entries, deflate, g),
            Content::Bytes(_) | Content::Absent => unreachable!("mutated as bytes above"),
        }
    }
}

/// Raw byte mutations, nearer the start (the headers) half of the time.
fn mutate_bytes(bytes: &mut Vec<u8>, g: &mut Gen) -> String {
    let n = bytes.len();
    let at = g.position(n, 512);
    match g.below(8) {
        0 if n > 0 => {
            let bit = g.below(8);
            bytes[at] ^= 1 << bit;
            format!("bit {bit} of byte {at} flipped")
        }
        1 if n > 0 => {
            let b = g.pick(&[0u8, 0xff, 0x80, b',', b'\n', b'"', b'{', b'.']);
            bytes[at] = b;
            format!("byte {at} set to {b:#04x}")
        }
        2 => {
            let insert: Vec<u8> = (0..1 + g.below(8)).map(|_| g.below(256) as u8).collect();
            let what = format!("bytes {insert:02x?} inserted at {at}");
            bytes.splice(at..at, insert);
            what
        }
        3 => {
            let end = (at + 1 + g.below(64)).min(n);
            bytes.drain(at..end);
            format!("bytes {at}..{end} deleted")
        }
        4 => {
            bytes.truncate(at);
            format!("truncated to {at} bytes")
        }
        5 if n > 0 => {
            let from = g.below(n);
            let chunk = bytes[from..(from + 1 + g.below(256)).min(n)].to_vec();
            let what = format!("{} bytes from {from} copied to {at}", chunk.len());
            bytes.splice(at..at, chunk);
            what
        }
        6 if n >= 8 => {
            let at = at.min(n - 8);
            let v = g.pick(&[0u64, u64::MAX, 1 << 31, 1 << 63, u32::MAX as u64]);
            bytes[at..at + 8].copy_from_slice(&v.to_le_bytes());
            format!("u64 {v:#x} written at {at}")
        }
        _ => {
            bytes.clear();
            "emptied".into()
        }
    }
}

/// Line and field mutations of text whose fields are split by `sep`.
fn mutate_text(bytes: &mut Vec<u8>, sep: u8, g: &mut Gen) -> String {
    let mut lines: Vec<Vec<u8>> = bytes.split(|b| *b == b'\n').map(<[u8]>::to_vec).collect();
    let n = lines.len();
    let i = g.position(n, 4);
    let line_of = |i: usize| i + 1;
    let what = match g.below(20) {
        0 => {
            lines.remove(i);
            format!("line {} dropped", line_of(i))
        }
        1 => {
            let copy = lines[i].clone();
            lines.insert(i, copy);
            format!("line {} duplicated", line_of(i))
        }
        2 => {
            let j = g.below(n);
            lines.swap(i, j);
            format!("lines {} and {} swapped", line_of(i), line_of(j))
        }
        3 => {
            let line = lines.remove(i);
            let j = g.below(lines.len() + 1);
            lines.insert(j, line);
            format!("line {} moved to {}", line_of(i), line_of(j))
        }
        4 => {
            let keep = g.position(n, 6);
            lines.truncate(keep);
            format!("only the first {keep} lines kept")
        }
        5 => {
            let cut = g.below(lines[i].len() + 1);
            lines.truncate(i + 1);
            lines[i].truncate(cut);
            format!("file cut in line {} at byte {cut}", line_of(i))
        }
        6..=8 => {
            let value = g.pick(FIELDS);
            let what = set_field(&mut lines[i], sep, g, value.as_bytes());
            format!("line {}: {what} set to {value:?}", line_of(i))
        }
        9 => {
            let factor = g.pick(FACTORS);
            let mut fields = split(&lines[i], sep);
            let k = g.below(fields.len());
            if let Some(v) = std::str::from_utf8(&fields[k])
                .ok()
                .and_then(|f| f.trim().parse::<f64>().ok())
            {
                fields[k] = format!("{}", v * factor).into_bytes();
            }
            lines[i] = fields.join(&sep);
            format!("line {}: field {} scaled by {factor}", line_of(i), k + 1)
        }
        10 => {
            let mut fields = split(&lines[i], sep);
            let k = g.below(fields.len());
            if g.chance(0.5) && fields.len() > 1 {
                fields.remove(k);
            } else {
                let copy = fields[k].clone();
                fields.insert(k, copy);
            }
            lines[i] = fields.join(&sep);
            format!("line {}: field {} dropped or doubled", line_of(i), k + 1)
        }
        11 if i > 0 => {
            // A repeated timestamp (an earlier one comes from swapping or moving lines).
            let previous = split(&lines[i - 1], sep)[0].clone();
            let what = set_field_at(&mut lines[i], sep, 0, &previous);
            format!("line {}: {what} copied from the line before", line_of(i))
        }
        12 => {
            let to = g.pick(b";\t |,");
            let all = g.chance(0.3);
            for (k, line) in lines.iter_mut().enumerate() {
                if all || k == i {
                    line.iter_mut().filter(|b| **b == sep).for_each(|b| *b = to);
                }
            }
            format!(
                "separator {:?} made {:?} (all lines: {all})",
                sep as char, to as char
            )
        }
        13 => {
            let mut fields = split(&lines[0], sep);
            let k = g.below(fields.len());
            let other = fields[g.below(fields.len())].clone();
            fields[k] = match g.below(4) {
                0 => fields[k].to_ascii_uppercase(),
                1 => [fields[k].as_slice(), b"_"].concat(),
                2 => Vec::new(),
                _ => other,
            };
            lines[0] = fields.join(&sep);
            format!("header field {} renamed", k + 1)
        }
        14 => {
            let bom: &[u8] = g.pick(&[
                &b"\xef\xbb\xbf"[..],
                b"\xff\xfe",
                b"\xef\xbb\xbf\xef\xbb\xbf",
            ]);
            lines[0].splice(0..0, bom.iter().copied());
            format!("byte-order mark {bom:02x?} prepended")
        }
        15 => {
            let bytes: &[u8] = g.pick(&[
                &b"\xff"[..],
                b"\xe9",
                b"\xc3",
                b"\0",
                b"\xc2\xa0",
                b"\r",
                b"\"",
            ]);
            let at = g.below(lines[i].len() + 1);
            lines[i].splice(at..at, bytes.iter().copied());
            format!("line {}: bytes {bytes:02x?} inserted at {at}", line_of(i))
        }
        16 => {
            let extra: &[u8] = g.pick(&[&b""[..], b"# comment", b"\r", b" ", b"1"]);
            lines.insert(i, extra.to_vec());
            format!(
                "line {:?} inserted at {}",
                String::from_utf8_lossy(extra),
                line_of(i)
            )
        }
        17 => {
            for line in &mut lines {
                line.push(b'\r');
            }
            "CRLF line ends".into()
        }
        18 => {
            let mut fields = split(&lines[i], sep);
            let (a, b) = (g.below(fields.len()), g.below(fields.len()));
            fields.swap(a, b);
            lines[i] = fields.join(&sep);
            format!(
                "line {}: fields {} and {} swapped",
                line_of(i),
                a + 1,
                b + 1
            )
        }
        _ => {
            let mut fields = split(&lines[i], sep);
            let k = g.below(fields.len());
            fields[k] = if fields[k].first() == Some(&b'"') {
                fields[k].iter().copied().filter(|b| *b != b'"').collect()
            } else {
                [&b"\""[..], &fields[k], b"\""].concat()
            };
            lines[i] = fields.join(&sep);
            format!("line {}: field {} quoted or unquoted", line_of(i), k + 1)
        }
    };
    *bytes = lines.join(&b'\n');
    what
}

fn split(line: &[u8], sep: u8) -> Vec<Vec<u8>> {
    line.split(|b| *b == sep).map(<[u8]>::to_vec).collect()
}

/// Sets a random field of `line` to `value`; returns which.
fn set_field(line: &mut Vec<u8>, sep: u8, g: &mut Gen, value: &[u8]) -> String {
    let k = g.below(split(line, sep).len());
    set_field_at(line, sep, k, value)
}

fn set_field_at(line: &mut Vec<u8>, sep: u8, k: usize, value: &[u8]) -> String {
    let mut fields = split(line, sep);
    fields[k] = value.to_vec();
    *line = fields.join(&sep);
    format!("field {}", k + 1)
}

/// One step into a JSON tree.
#[derive(Clone, Debug)]
enum Step {
    Key(String),
    Index(usize),
}

/// Every node's path below `value`.
fn paths(value: &Value, at: &mut Vec<Step>, out: &mut Vec<Vec<Step>>) {
    match value {
        Value::Object(map) => {
            for (k, v) in map {
                at.push(Step::Key(k.clone()));
                out.push(at.clone());
                paths(v, at, out);
                at.pop();
            }
        }
        Value::Array(items) => {
            for (i, v) in items.iter().enumerate() {
                at.push(Step::Index(i));
                out.push(at.clone());
                paths(v, at, out);
                at.pop();
            }
        }
        _ => {}
    }
}

fn node<'a>(value: &'a mut Value, path: &[Step]) -> &'a mut Value {
    path.iter().fold(value, |v, step| match step {
        Step::Key(k) => &mut v[k.as_str()],
        Step::Index(i) => &mut v[*i],
    })
}

/// Key and value mutations of a JSON or TOML tree.
fn mutate_tree(value: &mut Value, toml: bool, g: &mut Gen) -> String {
    let mut all = Vec::new();
    paths(value, &mut Vec::new(), &mut all);
    let Some(path) = (!all.is_empty()).then(|| all[g.below(all.len())].clone()) else {
        *value = g.pick(&tree_values(toml));
        return format!("document replaced by {value}");
    };
    let (parent_path, last) = path.split_at(path.len() - 1);
    let other = node(value, &all[g.below(all.len())]).clone();
    let parent = node(value, parent_path);
    let what = match (g.below(7), &last[0], parent) {
        (0, Step::Key(k), Value::Object(map)) => {
            map.remove(k);
            "removed".to_owned()
        }
        (0, Step::Index(i), Value::Array(items)) => {
            items.remove(*i);
            "removed".to_owned()
        }
        (1, Step::Key(k), Value::Object(map)) => {
            let v = map.remove(k).unwrap_or_default();
            let renamed = if g.chance(0.5) {
                k.to_ascii_uppercase()
            } else {
                format!("{k}x")
            };
            map.insert(renamed.clone(), v);
            format!("renamed {renamed:?}")
        }
        (2, _, Value::Object(map)) => {
            map.insert("unknown_key".into(), json!(1));
            "given a sibling unknown_key".to_owned()
        }
        (3, _, Value::Array(items)) => {
            let copy = items.clone();
            items.extend(copy);
            "doubled with its siblings".to_owned()
        }
        (4, step, parent) => {
            let v = node(parent, std::slice::from_ref(step));
            if let Some(x) = v.as_f64() {
                let factor = g.pick(FACTORS);
                let scaled = if v.is_i64() || v.is_u64() {
                    json!((x * factor) as i64)
                } else {
                    json!(x * factor)
                };
                *v = scaled;
                format!("scaled by {factor}")
            } else {
                *v = other;
                format!("replaced by another node's value {v}")
            }
        }
        (_, step, parent) => {
            let v = node(parent, std::slice::from_ref(step));
            *v = g.pick(&tree_values(toml));
            format!("set to {v}")
        }
    };
    format!("{}: {what}", describe(&path))
}

fn describe(path: &[Step]) -> String {
    path.iter()
        .map(|s| match s {
            Step::Key(k) => k.clone(),
            Step::Index(i) => i.to_string(),
        })
        .collect::<Vec<_>>()
        .join(".")
}

/// A `.npy` file of float64 `values` in rows of `cols` (version 1 or 2 and up: the header
/// length in 2 or 4 bytes).
fn npy_bytes(values: &[f64], cols: usize, header: Option<&str>, version: u8) -> Vec<u8> {
    let rows = values.len() / cols;
    let header = header.map_or_else(
        || format!("{{'descr': '<f8', 'fortran_order': False, 'shape': ({rows}, {cols}), }}"),
        str::to_owned,
    );
    let wide = version >= 2;
    let fixed = 6 + 2 + if wide { 4 } else { 2 };
    let mut text = header.into_bytes();
    while !(fixed + text.len() + 1).is_multiple_of(64) {
        text.push(b' ');
    }
    text.push(b'\n');
    let mut bytes = b"\x93NUMPY".to_vec();
    bytes.extend([version, 0]);
    if wide {
        bytes.extend((text.len() as u32).to_le_bytes());
    } else {
        bytes.extend((text.len() as u16).to_le_bytes());
    }
    bytes.extend(text);
    bytes.extend(values.iter().flat_map(|v| v.to_le_bytes()));
    bytes
}

fn mutate_npy(
    values: &mut Vec<f64>,
    cols: usize,
    header: &mut Option<String>,
    version: &mut u8,
    g: &mut Gen,
) -> String {
    let rows = values.len() / cols;
    let r = g.position(rows, 4);
    let c = g.below(cols);
    match g.below(9) {
        0 | 1 if rows > 0 => {
            let v = g.pick(FLOATS);
            values[r * cols + c] = v;
            format!("row {r} column {c} set to {v}")
        }
        2 if rows > 0 => {
            let f = g.pick(FACTORS);
            values[r * cols + c] *= f;
            format!("row {r} column {c} scaled by {f}")
        }
        3 if r > 0 => {
            values[r * cols] = values[(r - 1) * cols] - g.pick(&[0.0, 1.0, 1e6]);
            format!("row {r}: timestamp not after the row before")
        }
        4 if rows > 0 => {
            let row: Vec<f64> = values.drain(r * cols..(r + 1) * cols).collect();
            if g.chance(0.5) {
                let at = g.below(rows) * cols;
                values.splice(at..at, row.iter().copied().chain(row.iter().copied()));
            }
            format!("row {r} dropped or moved and doubled")
        }
        5 => {
            let keep = g.position(rows, 4);
            values.truncate(keep * cols);
            format!("only the first {keep} rows kept")
        }
        6 if rows > 0 && cols >= 11 => {
            values[r * cols + 7..r * cols + 11].fill(0.0);
            format!("row {r}: columns 7-10 zeroed")
        }
        7 => {
            *version = g.pick(&[2, 3, 0, 9]);
            format!("version {version}")
        }
        _ => {
            let descr = g.pick(&[
                "<f8", "<f4", ">f8", "<i8", "|b1", "<c16", "|O", "<U4", "f8", "x",
            ]);
            let order = g.pick(&["False", "True", "0"]);
            let shape = g.pick(&[
                format!("({rows}, {cols})"),
                format!("({}, {cols})", rows + 1),
                format!("({}, {cols})", rows.saturating_sub(1)),
                format!("({},)", rows * cols),
                format!("({rows}, {})", cols - 1),
                format!("({rows}, {cols}, 1)"),
                "()".into(),
                format!("(0, {cols})"),
                format!("(18446744073709551615, {cols})"),
                "(4294967296, 4294967296)".into(),
                format!("(-1, {cols})"),
            ]);
            let h = g.pick(&[
                format!("{{'descr': '{descr}', 'fortran_order': {order}, 'shape': {shape}, }}"),
                format!("{{'descr': '{descr}', 'shape': {shape}}}"),
                format!("{{'descr': '<f8', 'fortran_order': False, 'shape': {shape}"),
                "not a dictionary".into(),
            ]);
            let what = format!("header {h:?}");
            *header = Some(h);
            what
        }
    }
}

fn mutate_safetensors(
    header: &mut Value,
    data: &mut Vec<u8>,
    length: &mut Option<u64>,
    g: &mut Gen,
) -> String {
    let n = data.len();
    match g.below(8) {
        0 => {
            let v = g.pick(FLOATS) as f32;
            let at = g.below(n / 4) * 4;
            if n >= 4 {
                data[at..at + 4].copy_from_slice(&v.to_le_bytes());
            }
            format!("f32 {v} written at data byte {at}")
        }
        1 => {
            let keep = g.below(n + 1);
            data.truncate(keep);
            format!("data cut to {keep} bytes")
        }
        2 => {
            let text = serde_json::to_vec(header).map_or(0, |t| t.len() as u64);
            let l = g.pick(&[text + 1, text.saturating_sub(1), 0, u64::MAX, 1 << 32]);
            *length = Some(l);
            format!("header length {l}")
        }
        3..=5 => {
            let names: Vec<String> = header
                .as_object()
                .map(|m| m.keys().filter(|k| *k != "__metadata__").cloned().collect())
                .unwrap_or_default();
            if names.is_empty() {
                return format!("header {}", mutate_tree(header, false, g));
            }
            let name = names[g.below(names.len())].clone();
            let other = names[g.below(names.len())].clone();
            format!("tensor {name}: {}", mutate_tensor(header, &name, &other, g))
        }
        _ => format!("header {}", mutate_tree(header, false, g)),
    }
}

/// Mutates the entry `name` of a safetensors header (`other` is another entry's name).
fn mutate_tensor(header: &mut Value, name: &str, other: &str, g: &mut Gen) -> String {
    let map = header.as_object_mut().expect("a header with tensors");
    let Some(Value::Object(tensor)) = map.get_mut(name) else {
        map.remove(name);
        return "removed (not an object)".into();
    };
    match g.below(4) {
        0 => {
            let dtype = g.pick(&["F16", "BF16", "F64", "I64", "BOOL", "U8", "F8_E4M3", "XYZ"]);
            tensor.insert("dtype".into(), json!(dtype));
            format!("dtype {dtype}")
        }
        1 => {
            let mut dims: Vec<u64> = tensor
                .get("shape")
                .and_then(Value::as_array)
                .map(|a| a.iter().filter_map(Value::as_u64).collect())
                .unwrap_or_default();
            match g.below(5) {
                0 if !dims.is_empty() => dims[0] = dims[0].saturating_mul(2),
                1 => dims.push(1),
                2 => {
                    dims.pop();
                }
                3 => dims.insert(0, 0),
                _ => dims.insert(0, 1 << 40),
            }
            tensor.insert("shape".into(), json!(dims));
            format!("shape {dims:?}")
        }
        2 => {
            let offsets = tensor.get("data_offsets").cloned().unwrap_or_default();
            let (a, b) = (
                offsets[0].as_u64().unwrap_or(0),
                offsets[1].as_u64().unwrap_or(0),
            );
            let new = g.pick(&[
                [b, a],
                [a, b.saturating_add(4)],
                [a.saturating_add(2), b.saturating_add(2)],
                [a, a],
                [0, u64::MAX],
                [u64::MAX - 1, u64::MAX],
            ]);
            tensor.insert("data_offsets".into(), json!(new));
            format!("data_offsets {new:?}")
        }
        _ => {
            let v = map.remove(name).unwrap_or_default();
            let renamed = g.pick(&[format!("{name}x"), String::new(), other.to_owned()]);
            if g.chance(0.7) {
                map.insert(renamed.clone(), v);
            }
            format!("renamed {renamed:?} (or removed)")
        }
    }
}

/// A zip archive of `entries` (stored or deflated).
fn zip_bytes(entries: &[(String, Content)], deflate: bool) -> Vec<u8> {
    let method = if deflate {
        zip::CompressionMethod::Deflated
    } else {
        zip::CompressionMethod::Stored
    };
    let options = zip::write::SimpleFileOptions::default().compression_method(method);
    let mut writer = zip::ZipWriter::new(Cursor::new(Vec::new()));
    for (name, content) in entries {
        let Some(bytes) = content.bytes() else {
            continue;
        };
        // A name the writer refuses (a duplicate) leaves that entry out.
        if writer.start_file(name.as_str(), options).is_ok() {
            writer.write_all(&bytes).expect("write to memory");
        }
    }
    writer.finish().expect("zip in memory").into_inner()
}

fn mutate_zip(entries: &mut Vec<(String, Content)>, deflate: &mut bool, g: &mut Gen) -> String {
    let i = g.below(entries.len());
    match g.below(10) {
        0 => {
            let (name, _) = entries.remove(i);
            format!("entry {name} removed")
        }
        1 => {
            let name = entries[i].0.clone();
            let renamed = g.pick(&[
                name.to_ascii_lowercase(),
                format!("{name}x"),
                format!("nested/{name}"),
                format!("__MACOSX/{name}"),
                name.replace(".csv", ".txt"),
            ]);
            entries[i].0 = renamed.clone();
            format!("entry {name} renamed {renamed}")
        }
        2 => {
            *deflate = !*deflate;
            format!("deflated: {deflate}")
        }
        3 => {
            for (name, _) in entries.iter_mut() {
                name.insert_str(0, "export/");
            }
            "entries put in a folder".into()
        }
        _ => {
            let (name, content) = &mut entries[i];
            format!("entry {name}: {}", content.mutate(g))
        }
    }
}

/// A target: its seed files (relative paths), the path its call is given, and the call, which
/// returns the messages of its errors, or `Ok` for a valid result.
struct Target {
    name: &'static str,
    files: Vec<SeedFile>,
    entry: PathBuf,
    /// Cases run by default in the test suite.
    cases: u64,
    call: fn(&Path, &mut Gen) -> Result<(), Vec<String>>,
    fix_up: Option<FixUp>,
}

/// Brings a case's mutated files in line with each other (a model folder's digest), given the
/// seed's.
type FixUp = fn(&mut [SeedFile], &[SeedFile]);

/// What a case found.
enum Finding {
    Panic(String),
    /// An error whose message names no file of the input.
    Unnamed(String),
}

impl std::fmt::Display for Finding {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        match self {
            Finding::Panic(panic) => write!(f, "a panic: {panic}"),
            Finding::Unnamed(msg) => write!(f, "an error naming no file of the input: {msg}"),
        }
    }
}

thread_local! {
    /// Set while this thread runs a case: its panics are recorded, not printed.
    static CAPTURE: Cell<bool> = const { Cell::new(false) };
    static PANIC: RefCell<String> = const { RefCell::new(String::new()) };
}

/// The panic hook: quiet (and recording) on threads running a case, the previous hook elsewhere.
fn install_panic_hook() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if CAPTURE.get() {
                PANIC.with_borrow_mut(|p| *p = info.to_string());
            } else {
                previous(info);
            }
        }));
    });
}

fn env_u64(name: &str) -> Option<u64> {
    let text = std::env::var(name).ok()?;
    Some(
        text.parse()
            .unwrap_or_else(|_| panic!("{name}={text:?} is not a number")),
    )
}

/// The generator step that draws a case's call options (step 0 draws its mutation count).
const CALL: u64 = u64::MAX;

/// The generator of step `step` of case `case`.
fn gen(seed: u64, target: &str, case: u64, step: u64) -> Gen {
    let name = target.bytes().fold(0xcbf2_9ce4_8422_2325_u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x100_0000_01b3)
    });
    let mixed = seed
        .wrapping_mul(0x9e37_79b9_7f4a_7c15)
        .wrapping_add(name)
        .rotate_left(17)
        ^ case.wrapping_mul(0xbf58_476d_1ce4_e5b9)
        ^ step.wrapping_mul(0x94d0_49bb_1331_11eb);
    Gen(StdRng::seed_from_u64(mixed))
}

/// The folder a target's cases are written to, with what each file holds now.
struct Workdir {
    _dir: tempfile::TempDir,
    root: PathBuf,
    written: Vec<Option<Vec<u8>>>,
}

impl Workdir {
    /// In memory (`/dev/shm`) where there is one: on disk, replacing a file flushes it.
    fn new(name: &str, files: usize) -> Workdir {
        let shm = Path::new("/dev/shm");
        let prefix = format!("pdnav-fuzz-{name}-");
        let mut builder = tempfile::Builder::new();
        builder.prefix(&prefix);
        let dir = if shm.is_dir() {
            builder.tempdir_in(shm)
        } else {
            builder.tempdir()
        }
        .unwrap();
        Workdir {
            root: dir.path().to_path_buf(),
            _dir: dir,
            written: vec![None; files],
        }
    }

    /// Writes the files that differ from what is on disk.
    fn write(&mut self, files: &[SeedFile]) {
        for (k, (rel, content)) in files.iter().enumerate() {
            let bytes = content.bytes();
            if self.written[k] == bytes {
                continue;
            }
            let path = self.root.join(rel);
            match &bytes {
                Some(b) => {
                    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
                    std::fs::write(&path, b).unwrap();
                }
                None => std::fs::remove_file(&path).unwrap(),
            }
            self.written[k] = bytes;
        }
    }
}

/// The seed with the mutations `steps` (generator steps of `case`) applied; their descriptions.
fn mutated(target: &Target, seed: u64, case: u64, steps: &[u64]) -> (Vec<SeedFile>, Vec<String>) {
    let mut files = target.files.clone();
    let mut done = Vec::new();
    for &step in steps {
        let mut g = gen(seed, target.name, case, step);
        let k = g.below(files.len());
        let what = files[k].1.mutate(&mut g);
        done.push(format!("{}: {what}", files[k].0.display()));
    }
    if let Some(fix_up) = target.fix_up {
        fix_up(&mut files, &target.files);
    }
    (files, done)
}

/// Runs `target`'s call on `files` written into `work`, its options drawn by `g`.
fn run(target: &Target, work: &mut Workdir, files: &[SeedFile], mut g: Gen) -> Option<Finding> {
    work.write(files);
    let entry = work.root.join(&target.entry);
    CAPTURE.set(true);
    let outcome = catch_unwind(AssertUnwindSafe(|| (target.call)(&entry, &mut g)));
    CAPTURE.set(false);
    match outcome {
        Err(_) => Some(Finding::Panic(PANIC.take())),
        Ok(Ok(())) => None,
        Ok(Err(messages)) => {
            let root = work.root.display().to_string();
            messages
                .into_iter()
                .find(|m| !m.contains(&root))
                .map(Finding::Unnamed)
        }
    }
}

/// Runs a target's cases; fails with the first finding, shrunk.
fn fuzz(target: Target) {
    install_panic_hook();
    let cases = env_u64("PDNAV_FUZZ_CASES").unwrap_or(target.cases);
    let seed = env_u64("PDNAV_FUZZ_SEED").unwrap_or(0);
    let mut work = Workdir::new(target.name, target.files.len());
    let started = Instant::now();
    let seed_files = target.files.clone();
    if let Some(finding) = run(
        &target,
        &mut work,
        &seed_files,
        gen(seed, target.name, 0, CALL),
    ) {
        panic!("fuzz {}: the unmutated seed fails: {finding}", target.name);
    }
    let mut slowest = (0.0, 0);
    for case in 0..cases {
        let steps: Vec<u64> = (1..=1 + gen(seed, target.name, case, 0).below(4) as u64).collect();
        let case_started = Instant::now();
        let (files, _) = mutated(&target, seed, case, &steps);
        let finding = run(
            &target,
            &mut work,
            &files,
            gen(seed, target.name, case, CALL),
        );
        let seconds = case_started.elapsed().as_secs_f64();
        if seconds > slowest.0 {
            slowest = (seconds, case);
        }
        if let Some(finding) = finding {
            report(&target, &mut work, seed, case, steps, finding);
        }
    }
    println!(
        "fuzz {}: {cases} cases, 0 panics, 0 unnamed errors, {:.1} s (slowest case {case}: {:.1} ms; seed {seed})",
        target.name,
        started.elapsed().as_secs_f64(),
        slowest.0 * 1e3,
        case = slowest.1,
    );
}

/// Shrinks a finding (drops each mutation it persists without), keeps its files and fails.
fn report(
    target: &Target,
    work: &mut Workdir,
    seed: u64,
    case: u64,
    mut steps: Vec<u64>,
    finding: Finding,
) {
    let same_kind = |f: &Option<Finding>| {
        matches!(
            (f, &finding),
            (Some(Finding::Panic(_)), Finding::Panic(_))
                | (Some(Finding::Unnamed(_)), Finding::Unnamed(_))
        )
    };
    for k in (0..steps.len()).rev() {
        let mut fewer = steps.clone();
        fewer.remove(k);
        let (files, _) = mutated(target, seed, case, &fewer);
        if same_kind(&run(
            target,
            work,
            &files,
            gen(seed, target.name, case, CALL),
        )) {
            steps = fewer;
        }
    }
    let (files, done) = mutated(target, seed, case, &steps);
    let finding = run(target, work, &files, gen(seed, target.name, case, CALL)).unwrap_or(finding);
    let kept = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("fuzz")
        .join(target.name)
        .join(format!("seed{seed}-case{case}"));
    for (rel, content) in &files {
        if let Some(bytes) = content.bytes() {
            let path = kept.join(rel);
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            std::fs::write(path, bytes).unwrap();
        }
    }
    panic!(
        "fuzz {}: case {case} (PDNAV_FUZZ_SEED={seed}, mutation steps {steps:?}) found {finding}\n\
         mutations:\n  {}\nfiles kept in {}",
        target.name,
        done.join("\n  "),
        kept.display()
    );
}

/// pdnav-data's fixtures.
fn fixture(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../pdnav-data/tests/fixtures")
        .join(rel)
}

/// The first `n` lines of `text`.
fn head(text: &[u8], n: usize) -> Vec<u8> {
    let mut lines: Vec<&[u8]> = text.split(|b| *b == b'\n').take(n).collect();
    lines.push(b"");
    lines.join(&b'\n')
}

fn fixture_head(rel: &str, n: usize) -> Vec<u8> {
    head(&std::fs::read(fixture(rel)).unwrap(), n)
}

/// Loading options of a case: mostly the dataset's default orientation source.
fn options(g: &mut Gen) -> LoadOptions {
    let orientation = match g.below(10) {
        0 => Some(OrientationSource::Device),
        1 => Some(OrientationSource::GroundTruth),
        _ => None,
    };
    LoadOptions { orientation }
}

/// A result read from a mutated input must pass its own checks: a finding, reported as a panic.
fn valid<E: std::fmt::Display>(check: Result<(), E>) {
    if let Err(e) = check {
        panic!("read, but invalid: {e}");
    }
}

/// Detects the format at `path` and loads it as `format`: both errors are reported, a recording
/// loaded must be valid.
fn detect_and_load(path: &Path, format: Format, g: &mut Gen) -> Result<(), Vec<String>> {
    let mut errors = Vec::new();
    if let Err(e) = detect(path) {
        errors.push(e.to_string());
    }
    match load(path, Some(format), &options(g)) {
        Ok(rec) => valid(rec.validate()),
        Err(e) => errors.push(e.to_string()),
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(errors)
    }
}

fn loader(
    name: &'static str,
    files: Vec<(impl Into<PathBuf>, Content)>,
    entry: &str,
    cases: u64,
    call: fn(&Path, &mut Gen) -> Result<(), Vec<String>>,
) -> Target {
    Target {
        name,
        files: files.into_iter().map(|(p, c)| (p.into(), c)).collect(),
        entry: entry.into(),
        cases,
        call,
        fix_up: None,
    }
}

/// The EuRoC fixture's first `n` IMU and ground-truth lines.
fn euroc(n: usize) -> (Vec<u8>, Vec<u8>) {
    (
        fixture_head("euroc/synthetic_imu.csv", n),
        fixture_head("euroc/synthetic_groundtruth.csv", n),
    )
}

/// Rows of numbers of a headed CSV: `f` maps each row's fields to a new row.
fn map_rows(csv: &[u8], f: impl Fn(&[f64]) -> Vec<f64>) -> Vec<Vec<f64>> {
    std::str::from_utf8(csv)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
        .map(|l| {
            f(&l.split(',')
                .map(|v| v.trim().parse().unwrap())
                .collect::<Vec<f64>>())
        })
        .collect()
}

fn join_rows(rows: &[Vec<f64>], sep: &str) -> Vec<u8> {
    let mut text = String::new();
    for row in rows {
        let fields: Vec<String> = row.iter().map(|v| v.to_string()).collect();
        text.push_str(&fields.join(sep));
        text.push('\n');
    }
    text.into_bytes()
}

/// The zip fixture's entries, each cut to its first `n` lines.
fn zip_entries(rel: &str, n: usize) -> Vec<(String, Content)> {
    let mut archive = zip::ZipArchive::new(std::fs::File::open(fixture(rel)).unwrap()).unwrap();
    (0..archive.len())
        .map(|i| {
            let mut file = archive.by_index(i).unwrap();
            let mut bytes = Vec::new();
            std::io::Read::read_to_end(&mut file, &mut bytes).unwrap();
            let sep = if bytes.contains(&b';') { b';' } else { b',' };
            (
                file.name().unwrap().into_owned(),
                Content::Text {
                    bytes: head(&bytes, n),
                    sep,
                },
            )
        })
        .collect()
}

#[test]
fn fuzz_oxiod() {
    fuzz(loader(
        "oxiod",
        vec![
            (
                "syn/imu1.csv",
                Content::csv(fixture_head("oxiod/synthetic_imu.csv", 300)),
            ),
            (
                "syn/vi1.csv",
                Content::csv(fixture_head("oxiod/synthetic_vicon.csv", 300)),
            ),
        ],
        "syn/imu1.csv",
        500,
        |p, g| detect_and_load(p, Format::Oxiod, g),
    ));
}

#[test]
fn fuzz_ridi() {
    fuzz(loader(
        "ridi",
        vec![(
            "dan_bag1/processed/data.csv",
            Content::csv(fixture_head(
                "ridi/data_publish_v2/dan_bag1/processed/data.csv",
                300,
            )),
        )],
        "dan_bag1",
        1000,
        |p, g| detect_and_load(p, Format::Ridi, g),
    ));
}

fn ronin() -> Target {
    let dir = fixture("ronin/Data/a000_1");
    loader(
        "ronin",
        vec![
            (
                "a000_1/data.hdf5",
                Content::Bytes(std::fs::read(dir.join("data.hdf5")).unwrap()),
            ),
            (
                "a000_1/info.json",
                Content::json(&std::fs::read(dir.join("info.json")).unwrap()),
            ),
        ],
        "a000_1",
        1000,
        |p, g| detect_and_load(p, Format::Ronin, g),
    )
}

#[test]
fn fuzz_ronin() {
    fuzz(ronin());
}

#[test]
fn fuzz_tlio() {
    let dir = fixture("tlio/1008221029329889");
    let npy = std::fs::read(dir.join("imu0_resampled.npy")).unwrap();
    let values: Vec<f64> = npy[128..]
        .chunks_exact(8)
        .take(300 * 17)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
        .collect();
    let description = std::fs::read(dir.join("imu0_resampled_description.json")).unwrap();
    fuzz(loader(
        "tlio",
        vec![
            (
                "1008221029329889/imu0_resampled.npy",
                Content::Npy {
                    values,
                    cols: 17,
                    header: None,
                    version: 1,
                },
            ),
            (
                "1008221029329889/imu0_resampled_description.json",
                Content::json(&description),
            ),
        ],
        "1008221029329889",
        2000,
        |p, g| detect_and_load(p, Format::Tlio, g),
    ));
}

#[test]
fn fuzz_euroc() {
    let (imu, gt) = euroc(400);
    fuzz(loader(
        "euroc",
        vec![
            ("V1_01/mav0/imu0/data.csv", Content::csv(imu)),
            (
                "V1_01/mav0/state_groundtruth_estimate0/data.csv",
                Content::csv(gt),
            ),
        ],
        "V1_01",
        500,
        |p, g| detect_and_load(p, Format::Euroc, g),
    ));
}

#[test]
fn fuzz_tumvi() {
    // The EuRoC fixture's ground truth as motion capture (timestamp, position, quaternion).
    let (imu, gt) = euroc(400);
    let mut mocap = b"#timestamp [ns],p_x,p_y,p_z,q_w,q_x,q_y,q_z\n".to_vec();
    for line in std::str::from_utf8(&gt).unwrap().lines().skip(1) {
        let fields: Vec<&str> = line.split(',').take(8).collect();
        mocap.extend(fields.join(",").bytes().chain([b'\n']));
    }
    fuzz(loader(
        "tumvi",
        vec![
            ("dataset-room1_512/mav0/imu0/data.csv", Content::csv(imu)),
            (
                "dataset-room1_512/mav0/mocap0/data.csv",
                Content::csv(mocap),
            ),
        ],
        "dataset-room1_512",
        1000,
        |p, g| detect_and_load(p, Format::Tumvi, g),
    ));
}

#[test]
fn fuzz_advio() {
    // The EuRoC fixture in ADVIO's conventions: seconds, 100 Hz, positions as (x, z, y), the
    // quaternion world -> camera (the IMU's own frame here).
    let (imu, gt) = euroc(1600);
    let every_other = |rows: Vec<Vec<f64>>| rows.into_iter().step_by(2).collect::<Vec<_>>();
    let imu_rows = |at: usize| {
        every_other(map_rows(&imu, |r| {
            vec![r[0] * 1e-9, r[at], r[at + 1], r[at + 2]]
        }))
    };
    let pose = every_other(map_rows(&gt, |r| {
        vec![r[0] * 1e-9, r[1], r[3], r[2], r[4], -r[5], -r[6], -r[7]]
    }));
    fuzz(loader(
        "advio",
        vec![
            (
                "advio-01/ground-truth/pose.csv",
                Content::csv(join_rows(&pose, ",")),
            ),
            (
                "advio-01/iphone/accelerometer.csv",
                Content::csv(join_rows(&imu_rows(4), ",")),
            ),
            (
                "advio-01/iphone/gyro.csv",
                Content::csv(join_rows(&imu_rows(1), ",")),
            ),
            (
                "advio-01/iphone/arkit.csv",
                Content::csv(join_rows(&pose, ",")),
            ),
        ],
        "advio-01",
        300,
        |p, g| {
            let loaded = detect_and_load(p, Format::Advio, g);
            match advio::arkit_trajectory(&p.join("iphone/arkit.csv")) {
                Ok(track) => {
                    valid(track.validate());
                    loaded
                }
                Err(e) => Err([loaded.err().unwrap_or_default(), vec![e.to_string()]].concat()),
            }
        },
    ));
}

#[test]
fn fuzz_phone() {
    fuzz(loader(
        "phone",
        vec![(
            "walk.csv",
            Content::csv(fixture_head("phone/walk_150hz.csv", 300)),
        )],
        "walk.csv",
        1000,
        |p, g| detect_and_load(p, Format::Phone, g),
    ));
}

#[test]
fn fuzz_sensor_logger() {
    let files = [
        "Accelerometer.csv",
        "Gravity.csv",
        "Gyroscope.csv",
        "Metadata.csv",
        "Orientation.csv",
        "TotalAcceleration.csv",
    ];
    let seed = files
        .iter()
        .map(|f| {
            let rel = format!("phone_apps/sensor_logger/android/{f}");
            (format!("export/{f}"), Content::csv(fixture_head(&rel, 200)))
        })
        .collect::<Vec<_>>();
    fuzz(loader("sensor_logger", seed, "export", 500, |p, g| {
        detect_and_load(p, Format::SensorLogger, g)
    }));
}

#[test]
fn fuzz_sensor_logger_zip() {
    let zip = Content::Zip {
        entries: zip_entries("phone_apps/sensor_logger/ios.zip", 200),
        deflate: true,
    };
    fuzz(loader(
        "sensor_logger_zip",
        vec![("ios.zip", zip)],
        "ios.zip",
        500,
        |p, g| detect_and_load(p, Format::SensorLogger, g),
    ));
}

#[test]
fn fuzz_phyphox() {
    let dir = "phone_apps/phyphox/simple_ios";
    fuzz(loader(
        "phyphox",
        vec![
            (
                "ios/Accelerometer.csv",
                Content::csv(fixture_head(&format!("{dir}/Accelerometer.csv"), 200)),
            ),
            (
                "ios/Gyroscope.csv",
                Content::csv(fixture_head(&format!("{dir}/Gyroscope.csv"), 200)),
            ),
            (
                "ios/meta/device.csv",
                Content::csv(fixture_head(&format!("{dir}/meta/device.csv"), 20)),
            ),
        ],
        "ios",
        1000,
        |p, g| detect_and_load(p, Format::Phyphox, g),
    ));
}

#[test]
fn fuzz_phyphox_zip() {
    let zip = Content::Zip {
        entries: zip_entries("phone_apps/phyphox/simple_android.zip", 200),
        deflate: true,
    };
    fuzz(loader(
        "phyphox_zip",
        vec![("android.zip", zip)],
        "android.zip",
        500,
        |p, g| detect_and_load(p, Format::Phyphox, g),
    ));
}

#[test]
fn fuzz_tum() {
    let (_, gt) = euroc(300);
    let poses = map_rows(&gt, |r| {
        vec![r[0] * 1e-9, r[1], r[2], r[3], r[5], r[6], r[7], r[4]]
    });
    let mut text = b"# t x y z qx qy qz qw\n".to_vec();
    text.extend(join_rows(&poses, " "));
    fuzz(loader(
        "tum",
        vec![(
            "traj.tum",
            Content::Text {
                bytes: text,
                sep: b' ',
            },
        )],
        "traj.tum",
        3000,
        |p, _| match pdnav_core::io::read_tum(p) {
            Ok(track) => {
                valid(track.validate());
                Ok(())
            }
            Err(e) => Err(vec![e.to_string()]),
        },
    ));
}

#[test]
fn fuzz_run_config() {
    let text =
        std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/baselines.toml"))
            .unwrap();
    let table: toml::Table = toml::from_str(std::str::from_utf8(&text).unwrap()).unwrap();
    let value = serde_json::to_value(table).unwrap();
    fuzz(loader(
        "run_config",
        vec![("run.toml", Content::Tree { value, toml: true })],
        "run.toml",
        5000,
        |p, _| {
            pdnav_train::config::RunConfig::load(p)
                .map(|_| ())
                .map_err(|e| vec![e.to_string()])
        },
    ));
}

/// A narrow baseline's model folder (random weights).
fn baseline_folder() -> Vec<SeedFile> {
    use pdnav_baselines::{save_baseline, Architecture, Baseline, BaselinePreset};
    let dir = tempfile::tempdir().unwrap();
    let mut cfg = BaselinePreset::RoninTcnPd.config();
    let Architecture::RoninTcn(tcn) = &mut cfg.network else {
        unreachable!("ronin-tcn-pd is a TCN")
    };
    tcn.channels = vec![4, 4];
    let model = Baseline::new(&cfg, &burn::prelude::Device::flex()).unwrap();
    save_baseline(dir.path(), &model, &cfg).unwrap();
    model_folder(dir.path(), "world")
}

/// A PD model folder far narrower than `tiny` (8 channels, no text), random weights.
fn pd_folder() -> Vec<SeedFile> {
    use pdnav_model::pedestrian_diffusion::{save_pd, PdConfig, PedestrianDiffusion};
    let dir = tempfile::tempdir().unwrap();
    let mut cfg = PdConfig::tiny();
    cfg.unet = cfg
        .unet
        .with_block_out_channels(vec![8, 8])
        .with_norm_num_groups(4)
        .with_attention_head_dim(4)
        .with_cross_attention_dim(8);
    (cfg.vae.hidden, cfg.vae.latent, cfg.vae.groups) = (8, 8, 4);
    cfg.text = pdnav_model::text::TextEncoderConfig::None { context_dim: 8 };
    let model = PedestrianDiffusion::new(&cfg, &burn::prelude::Device::flex()).unwrap();
    save_pd(dir.path(), &model, &cfg).unwrap();
    model_folder(dir.path(), "heading")
}

/// The files of the model folder `dir` as a seed, with a `training.json` of windows in `frame`.
fn model_folder(dir: &Path, frame: &str) -> Vec<SeedFile> {
    let read = |f: &str| std::fs::read(dir.join(f)).unwrap();
    let weights = read("model.safetensors");
    let length = u64::from_le_bytes(weights[..8].try_into().unwrap()) as usize;
    let training = json!({"datasets": ["OxIOD"], "orientation": "device",
        "prompt_template": "paper", "training_prompts": [], "frame": frame});
    vec![
        (
            "model/config.json".into(),
            Content::json(&read("config.json")),
        ),
        (
            "model/model.safetensors".into(),
            Content::Safetensors {
                header: serde_json::from_slice(&weights[8..8 + length]).unwrap(),
                data: weights[8 + length..].to_vec(),
                length: None,
            },
        ),
        (
            "model/model.safetensors.sha256".into(),
            Content::Text {
                bytes: read("model.safetensors.sha256"),
                sep: b' ',
            },
        ),
        (
            "model/training.json".into(),
            Content::Tree {
                value: training,
                toml: false,
            },
        ),
    ]
}

/// Keeps a model folder's case past what the loader only warns about on stderr: the digest of
/// mutated weights is written unless the digest file itself was mutated, and a removed digest
/// or `training.json` is put back.
fn model_fix_up(files: &mut [SeedFile], seed: &[SeedFile]) {
    for k in [2, 3] {
        if files[k].1 == Content::Absent {
            files[k].1 = seed[k].1.clone();
        }
    }
    if let (true, Some(weights)) = (files[2].1 == seed[2].1, files[1].1.bytes()) {
        let hex: String = Sha256::digest(&weights)
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect();
        files[2].1 = Content::Text {
            bytes: format!("{hex}  model.safetensors\n").into_bytes(),
            sep: b' ',
        };
    }
}

fn model_target(name: &'static str, files: Vec<SeedFile>, cases: u64) -> Target {
    Target {
        name,
        files,
        entry: "model".into(),
        cases,
        call: |p, _| {
            pdnav_eval::estimators::load(p)
                .map(|_| ())
                .map_err(|e| vec![e.to_string()])
        },
        fix_up: Some(model_fix_up),
    }
}

#[test]
fn fuzz_model_folder() {
    fuzz(model_target("model_folder", baseline_folder(), 1000));
}

#[test]
fn fuzz_pd_model_folder() {
    fuzz(model_target("pd_model_folder", pd_folder(), 30));
}

/// The seed of `target` edited by `edit` (a finding), written into a folder of its own; the
/// path its call is given.
fn finding(target: &Target, edit: impl FnOnce(&mut [SeedFile])) -> (Workdir, PathBuf) {
    let mut files = target.files.clone();
    edit(&mut files);
    if let Some(fix_up) = target.fix_up {
        fix_up(&mut files, &target.files);
    }
    let mut work = Workdir::new(target.name, files.len());
    work.write(&files);
    let entry = work.root.join(&target.entry);
    (work, entry)
}

/// The JSON tree of a seed file.
fn tree(content: &mut Content) -> &mut Value {
    match content {
        Content::Tree { value, .. } => value,
        _ => unreachable!("a JSON seed file"),
    }
}

/// `ronin`, seed 1 case 14506: a `start_frame` of 2^64 − 1 in `info.json` overflowed the check
/// that it leaves two rows.
#[test]
fn fuzz_regression_ronin_start_frame_overflow() {
    let (_work, seq) = finding(&ronin(), |files| {
        tree(&mut files[1].1)["start_frame"] = json!(u64::MAX);
    });
    let e = load(&seq, Some(Format::Ronin), &LoadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("info.json") && e.contains("start_frame"), "{e}");
}

/// `model_folder`, seed 0 case 2045: a TCN kernel of 2^64 − 1 in `config.json` overflowed the
/// weight-norm initialisation (validation now bounds the network's FLOPs).
#[test]
fn fuzz_regression_baseline_kernel_overflow() {
    let target = model_target("model_folder", baseline_folder(), 0);
    let (_work, model) = finding(&target, |files| {
        tree(&mut files[0].1)["network"]["ronin_tcn"]["kernel"] = json!(u64::MAX);
    });
    let Err(e) = pdnav_eval::estimators::load(&model) else {
        panic!("a 2^64 − 1 kernel loaded");
    };
    let e = e.to_string();
    assert!(e.contains("config.json") && e.contains("FLOPs"), "{e}");
}
