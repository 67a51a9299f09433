//! Bounded reading of every file and stdin input (scenario, URDF, vehicle, JSON cases).
//!
//! [`read_text`] is the one reader: it refuses, before reading, a path that is a directory, a
//! FIFO, a device or a socket, and a regular file larger than the `input_bytes` budget; it then
//! reads at most `input_bytes + 1` bytes in chunks and stops at the first NUL byte (binary data)
//! or invalid UTF-8 sequence, so `/dev/zero`, `/dev/urandom` or a binary file piped to stdin fail
//! within the first chunk. A leading UTF-8 byte-order mark is dropped. [`check_file`] is the
//! same test without reading, for files a library reads itself (URDF, vehicle files).
//!
//! Also here: [`toml_error`], the message of a TOML syntax error with its caret diagram on the
//! lines below (and the key of a duplicate key), and [`abbreviate`] for long lists.

use crate::SimError;
use std::io::Read;
use std::path::Path;

/// Default `input_bytes` budget: 256 MiB.
pub const DEFAULT_INPUT_BYTES: u64 = 256 << 20;

/// The name used for `-` in messages.
pub const STDIN_NAME: &str = "<stdin>";

fn input_err(path: &str, reason: impl Into<String>) -> SimError {
    SimError::Input {
        path: path.to_string(),
        reason: reason.into(),
    }
}

fn file_kind(ft: &std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if ft.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if ft.is_char_device() {
            return "a character device";
        }
        if ft.is_block_device() {
            return "a block device";
        }
        if ft.is_socket() {
            return "a socket";
        }
    }
    if ft.is_dir() {
        "a directory"
    } else {
        "not a regular file"
    }
}

/// Checks, without reading, that `path` is a regular file of at most `max_bytes` bytes (symbolic
/// links are followed). Errors name the file.
pub fn check_file(path: &Path, max_bytes: u64) -> Result<u64, SimError> {
    let name = path.display().to_string();
    let md = std::fs::metadata(path).map_err(|e| {
        if e.kind() == std::io::ErrorKind::NotFound {
            input_err(&name, "file does not exist")
        } else {
            SimError::Io {
                path: path.to_path_buf(),
                source: e,
            }
        }
    })?;
    let ft = md.file_type();
    if !ft.is_file() {
        return Err(input_err(
            &name,
            format!(
                "is {}, not a regular file (give a file; `-` reads stdin where supported)",
                file_kind(&ft)
            ),
        ));
    }
    if md.len() > max_bytes {
        return Err(too_large(&name, md.len() as u128, max_bytes));
    }
    Ok(md.len())
}

fn too_large(name: &str, count: u128, limit: u64) -> SimError {
    SimError::Limit {
        name: "input_bytes",
        key: name.to_string(),
        what: "reading the file".into(),
        count,
        limit,
    }
}

/// Most lines a TOML file (vehicle or scenario) may have: the parser takes about 50 bytes of
/// memory per line, so this keeps a hostile file of blank lines near 50 MB.
pub const MAX_TOML_LINES: usize = 1_000_000;

/// Reads `path` (`-` = stdin) as UTF-8 text of at most `max_bytes` bytes; see the module doc.
pub fn read_text(path: &str, max_bytes: u64) -> Result<String, SimError> {
    if path == "-" {
        let stdin = std::io::stdin();
        let lock = stdin.lock();
        return read_stream(lock, STDIN_NAME, max_bytes);
    }
    let p = Path::new(path);
    check_file(p, max_bytes)?;
    let f = std::fs::File::open(p).map_err(|e| SimError::Io {
        path: p.to_path_buf(),
        source: e,
    })?;
    read_stream(f, path, max_bytes)
}

/// [`read_text`] for a path.
pub fn read_path(path: &Path, max_bytes: u64) -> Result<String, SimError> {
    read_text(&path.display().to_string(), max_bytes)
}

/// Reads a stream in chunks with the checks of [`read_text`]; `name` is used in messages.
pub fn read_stream(mut r: impl Read, name: &str, max_bytes: u64) -> Result<String, SimError> {
    const CHUNK: usize = 1 << 16;
    let mut buf: Vec<u8> = Vec::new();
    let mut checked = 0usize;
    let mut chunk = vec![0u8; CHUNK];
    loop {
        let got = match r.read(&mut chunk) {
            Ok(0) => break,
            Ok(k) => k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(input_err(name, format!("cannot read: {e}"))),
        };
        if buf.len() as u64 + got as u64 > max_bytes {
            return Err(too_large(name, buf.len() as u128 + got as u128, max_bytes));
        }
        let start = buf.len();
        buf.extend_from_slice(&chunk[..got]);
        if let Some(i) = buf[start..].iter().position(|b| *b == 0) {
            return Err(input_err(
                name,
                format!(
                    "binary data (NUL byte at offset {}); expected UTF-8 text",
                    start + i
                ),
            ));
        }
        match std::str::from_utf8(&buf[checked..]) {
            Ok(_) => checked = buf.len(),
            Err(e) => {
                if e.error_len().is_some() {
                    return Err(not_utf8(name, checked + e.valid_up_to()));
                }
                checked += e.valid_up_to();
            }
        }
    }
    if checked != buf.len() {
        return Err(not_utf8(name, checked));
    }
    let mut s = String::from_utf8(buf).map_err(|e| not_utf8(name, e.utf8_error().valid_up_to()))?;
    if s.starts_with('\u{feff}') {
        s.drain(..3);
    }
    Ok(s)
}

fn not_utf8(name: &str, at: usize) -> SimError {
    input_err(
        name,
        format!("not UTF-8 text (invalid byte sequence at offset {at})"),
    )
}

/// A TOML syntax error of `text` as `(line, message)`: the message is the parser's first line
/// (for a duplicate key with the key named), followed by the caret diagram on its own lines.
pub fn toml_error(text: &str, e: &toml::de::Error) -> (usize, String) {
    let mut msg = e.message().trim().to_string();
    let Some(span) = e.span() else {
        return (0, msg);
    };
    let start = span.start.min(text.len());
    let end = span.end.clamp(start, text.len());
    let line = text[..start].matches('\n').count() + 1;
    if msg.starts_with("duplicate key") && !msg.contains('`') {
        let key = text.get(start..end).unwrap_or("").trim();
        if !key.is_empty() {
            msg = format!("duplicate key `{}`", clip(key, 80));
        }
    }
    let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[start..].find('\n').map_or(text.len(), |i| start + i);
    let src = &text[line_start..line_end];
    let col = text[line_start..start].chars().count();
    let width = text[start..end.min(line_end)].chars().count().max(1);
    let (src, col, width) = if src.chars().count() > 120 {
        // Long (e.g. minified) lines: show 60 characters around the error.
        let from = col.saturating_sub(30);
        let shown: String = src.chars().skip(from).take(60).collect();
        (shown, col - from, width.min(60 - (col - from).min(59)))
    } else {
        (src.to_string(), col, width)
    };
    let gutter = line.to_string().len();
    msg = format!(
        "{msg}\n{:gutter$} |\n{line} | {src}\n{:gutter$} | {}{}",
        "",
        "",
        " ".repeat(col),
        "^".repeat(width)
    );
    (line, msg)
}

fn clip(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        format!("{}…", s.chars().take(n).collect::<String>())
    }
}

/// `a, b, c` for short lists; `first, …, last (N <what>)` beyond 8 items.
pub fn abbreviate<S: AsRef<str>>(items: &[S], what: &str) -> String {
    if items.len() <= 8 {
        items
            .iter()
            .map(|s| s.as_ref())
            .collect::<Vec<_>>()
            .join(", ")
    } else {
        format!(
            "{}, …, {} ({} {what})",
            items[0].as_ref(),
            items[items.len() - 1].as_ref(),
            items.len()
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stream_checks() {
        let ok = read_stream(&b"\xef\xbb\xbf  {\"a\": 1}  "[..], "x", 100).unwrap();
        assert_eq!(ok, "  {\"a\": 1}  ");
        let e = read_stream(&b"ab\0cd"[..], "f.json", 100).unwrap_err();
        assert!(e.to_string().contains("NUL byte at offset 2"), "{e}");
        let e = read_stream(&b"ab\xffcd"[..], "f.json", 100).unwrap_err();
        assert!(e.to_string().contains("not UTF-8"), "{e}");
        // a multi-byte character cut at the end of the stream
        let e = read_stream(&"é".as_bytes()[..1], "f", 100).unwrap_err();
        assert!(e.to_string().contains("not UTF-8"), "{e}");
        let e = read_stream(&[b' '; 101][..], "big.toml", 100).unwrap_err();
        assert!(
            matches!(
                e,
                SimError::Limit {
                    name: "input_bytes",
                    ..
                }
            ),
            "{e}"
        );
        // /dev/zero-like: an endless stream stops at the first chunk
        let e = read_stream(std::io::repeat(0), "<stdin>", 1 << 30).unwrap_err();
        assert!(e.to_string().contains("NUL"), "{e}");
    }

    #[test]
    fn directory_is_refused_by_name() {
        let e = read_text(".", 100).unwrap_err();
        assert!(e.to_string().contains("a directory"), "{e}");
    }

    #[test]
    fn duplicate_key_is_named_with_caret() {
        let text = "[sim]\nduration = 1\nduration = 2\n";
        let e = toml::from_str::<toml::Table>(text).unwrap_err();
        let (line, msg) = toml_error(text, &e);
        assert_eq!(line, 3);
        assert!(msg.starts_with("duplicate key `duration`"), "{msg}");
        assert!(msg.contains("\n3 | duration = 2\n  | ^"), "{msg}");
    }

    #[test]
    fn lists_are_abbreviated() {
        let v: Vec<String> = (1..=3000).map(|i| format!("joint{i}")).collect();
        assert_eq!(
            abbreviate(&v, "joints"),
            "joint1, …, joint3000 (3000 joints)"
        );
        assert_eq!(abbreviate(&["a", "b"], "joints"), "a, b");
    }
}

/// Parses JSON `text` (from `name`) into a [`serde_json::Value`] holding at most `max_values`
/// values (every number, string, array, object counts one): a parsed value takes ~32 bytes
/// whatever its text length, so the count bounds the memory. A key repeated in an object is an
/// error naming it; nesting beyond 128 levels is refused by the parser.
pub fn parse_json(text: &str, name: &str, max_values: u64) -> Result<serde_json::Value, SimError> {
    use serde::de::DeserializeSeed;
    let counter = std::cell::Cell::new(0u64);
    let mut de = serde_json::Deserializer::from_str(text);
    let seed = Bounded {
        count: &counter,
        max: max_values,
    };
    let v = seed.deserialize(&mut de).and_then(|v| de.end().map(|_| v));
    v.map_err(|e| {
        if counter.get() > max_values {
            SimError::Limit {
                name: "input_bytes",
                key: name.to_string(),
                what: "parsing the JSON (values; at most input_bytes / 16)".into(),
                count: counter.get() as u128,
                limit: max_values,
            }
        } else {
            input_err(name, format!("not valid JSON: {e}"))
        }
    })
}

struct Bounded<'c> {
    count: &'c std::cell::Cell<u64>,
    max: u64,
}

impl Bounded<'_> {
    fn tick<E: serde::de::Error>(&self) -> Result<(), E> {
        let c = self.count.get() + 1;
        self.count.set(c);
        if c > self.max {
            return Err(E::custom(format!("more than {} values", self.max)));
        }
        Ok(())
    }
    fn again(&self) -> Bounded<'_> {
        Bounded {
            count: self.count,
            max: self.max,
        }
    }
}

impl<'de> serde::de::DeserializeSeed<'de> for Bounded<'_> {
    type Value = serde_json::Value;
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> serde::de::Visitor<'de> for Bounded<'_> {
    type Value = serde_json::Value;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a JSON value")
    }
    fn visit_bool<E: serde::de::Error>(self, v: bool) -> Result<Self::Value, E> {
        self.tick()?;
        Ok(serde_json::Value::Bool(v))
    }
    fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Self::Value, E> {
        self.tick()?;
        Ok(v.into())
    }
    fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Self::Value, E> {
        self.tick()?;
        Ok(v.into())
    }
    fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Self::Value, E> {
        self.tick()?;
        Ok(serde_json::Number::from_f64(v)
            .map_or(serde_json::Value::Null, serde_json::Value::Number))
    }
    fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Self::Value, E> {
        self.tick()?;
        Ok(serde_json::Value::String(v.to_string()))
    }
    fn visit_unit<E: serde::de::Error>(self) -> Result<Self::Value, E> {
        self.tick()?;
        Ok(serde_json::Value::Null)
    }
    fn visit_none<E: serde::de::Error>(self) -> Result<Self::Value, E> {
        self.visit_unit()
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut a: A) -> Result<Self::Value, A::Error> {
        self.tick()?;
        let mut v = Vec::new();
        while let Some(x) = a.next_element_seed(self.again())? {
            v.push(x);
        }
        Ok(serde_json::Value::Array(v))
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut a: A) -> Result<Self::Value, A::Error> {
        self.tick()?;
        let mut m = serde_json::Map::new();
        while let Some(k) = a.next_key::<String>()? {
            if m.contains_key(&k) {
                return Err(serde::de::Error::custom(format!("duplicate key {k:?}")));
            }
            let v = a.next_value_seed(self.again())?;
            m.insert(k, v);
        }
        Ok(serde_json::Value::Object(m))
    }
}

#[cfg(test)]
mod json_tests {
    use super::*;

    #[test]
    fn json_is_bounded_and_names_duplicates() {
        let v = parse_json("  [1, 2.5, {\"a\": null}]  ", "f", 100).unwrap();
        assert_eq!(v[1], 2.5);
        let e = parse_json("[1,2,3,4,5]", "f", 3).unwrap_err();
        assert!(matches!(e, SimError::Limit { .. }), "{e}");
        let e = parse_json("{\"N\": 1, \"N\": 2}", "f", 100).unwrap_err();
        assert!(e.to_string().contains("duplicate key \"N\""), "{e}");
        let deep = "[".repeat(10_000);
        assert!(parse_json(&deep, "f", 1 << 20).is_err());
        assert!(parse_json("[1] x", "f", 100).is_err());
    }
}
