//! Leaf values of the scenario schema, and how a bad value names its key.
//!
//! Contract: every leaf type below (a finite number, a string, a flag, a vector, a table, a
//! named choice) deserializes from the TOML value at its key and, when the value is wrong,
//! fails with the message of the scenario reference (`expected a number, got string`,
//! `value is NaN; only finite numbers are allowed`, ...), the TOML type named as TOML names it
//! (`integer`, `float`, `string`, `boolean`, `datetime`, `array`, `table`).
//!
//! Keys: `serde_path_to_error` tracks the dotted path of the field being read
//! (`controller.Q`). A leaf that fails *below* its key (entry `[3]` of a vector, row and
//! column `[1][2]` of a matrix, `lock.<joint>`) says so with [`below`]: its message carries the
//! relative key, and [`locate`] joins it to the tracked path. `locate` also words serde's own
//! two messages as the reference does: an unknown field (`unknown key (expected one of: …)`)
//! and a missing one (`missing required key`).

use serde::de::{self, DeserializeOwned, Deserializer};
use serde::Deserialize;
use std::fmt::Display;
use toml::Value;

/// Separates the relative key from the reason in a [`below`] message (a control character no
/// scenario key or reason contains).
const MARK: char = '\u{1f}';

/// An error at the relative key `sub` below the key being read (`"[3]"`, `"[1][2]"`, `"j1"`).
pub(super) fn below<E: de::Error>(sub: &str, reason: impl Display) -> E {
    E::custom(format_args!("{MARK}{sub}{MARK}{reason}"))
}

/// `parent` and the relative key `rel` as one dotted key (`controller` + `Q[0]`, `initial.q` +
/// `[2]`, `` + `sim`).
pub(super) fn join(parent: &str, rel: &str) -> String {
    if parent.is_empty() || parent == "." {
        rel.to_string()
    } else if rel.is_empty() {
        parent.to_string()
    } else if rel.starts_with('[') {
        format!("{parent}{rel}")
    } else {
        format!("{parent}.{rel}")
    }
}

/// The names between backticks in a serde message, in order.
fn ticked(msg: &str) -> Vec<&str> {
    msg.split('`').skip(1).step_by(2).collect()
}

/// The dotted key and the reason of an error raised at `path` (`serde_path_to_error`'s
/// rendering, `"."` for the root) with message `msg`.
pub(super) fn locate(path: &str, msg: &str) -> (String, String) {
    if let Some(rest) = msg.strip_prefix(MARK) {
        if let Some((sub, reason)) = rest.split_once(MARK) {
            return (join(path, sub), reason.to_string());
        }
    }
    if msg.starts_with("unknown field `") {
        let names = ticked(msg);
        let field = names.first().copied().unwrap_or_default();
        // The tracked path already ends at the unknown key; an untracked one gets it appended.
        let key = if path.rsplit(['.', ']']).next() == Some(field) {
            join(path, "")
        } else {
            join(path, field)
        };
        let expected = names.get(1..).unwrap_or_default().join(", ");
        return (key, format!("unknown key (expected one of: {expected})"));
    }
    if msg.starts_with("missing field `") {
        let field = ticked(msg).first().copied().unwrap_or_default();
        return (join(path, field), "missing required key".into());
    }
    (join(path, ""), msg.to_string())
}

/// `T` read from `v`, its error as `(dotted key relative to v, reason)`.
pub(super) fn from_value<T: DeserializeOwned>(v: Value) -> Result<T, (String, String)> {
    serde_path_to_error::deserialize(v)
        .map_err(|e| locate(&e.path().to_string(), e.inner().message()))
}

/// The private key of a TOML datetime carried through serde (which would read it as a plain
/// string): [`wrap_datetimes`] stores each as the table `{ KEY = "<text>" }` before the schema
/// reads the document, and [`type_name`] names it `datetime`.
const DATETIME: &str = "\u{1f}datetime";

/// Whether `v` is a datetime wrapped by [`wrap_datetimes`].
pub(super) fn is_datetime(v: &Value) -> bool {
    matches!(v, Value::Table(t) if t.len() == 1 && t.get(DATETIME).is_some_and(Value::is_str))
}

/// Replaces every datetime below `v` by its wrapped form (see [`DATETIME`]).
pub(super) fn wrap_datetimes(v: &mut Value) {
    match v {
        Value::Datetime(d) => {
            let mut t = toml::Table::new();
            t.insert(DATETIME.into(), Value::String(d.to_string()));
            *v = Value::Table(t);
        }
        Value::Array(a) => a.iter_mut().for_each(wrap_datetimes),
        Value::Table(t) => t.iter_mut().for_each(|(_, v)| wrap_datetimes(v)),
        _ => {}
    }
}

/// The TOML type of `v` as TOML names it (`integer`, `float`, `string`, `boolean`,
/// `datetime`, `array`, `table`).
pub(super) fn type_name(v: &Value) -> &'static str {
    if is_datetime(v) {
        "datetime"
    } else {
        v.type_str()
    }
}

/// `expected <what>, got <TOML type>`.
pub(super) fn type_error(what: &str, v: &Value) -> String {
    format!("expected {what}, got {}", type_name(v))
}

/// A TOML integer or float as a number (`expected a number, got …` otherwise).
pub(super) fn number(v: &Value) -> Result<f64, String> {
    match v {
        Value::Float(f) => Ok(*f),
        Value::Integer(i) => Ok(*i as f64),
        other => Err(type_error("a number", other)),
    }
}

/// A finite number from a TOML integer or float.
pub(super) fn num(v: &Value) -> Result<f64, String> {
    let x = number(v)?;
    if !x.is_finite() {
        return Err(format!("value is {x}; only finite numbers are allowed"));
    }
    Ok(x)
}

/// An array of finite numbers; the error names the entry (`Some(i)`) or the whole value.
pub(super) fn vector(v: &Value) -> Result<Vec<f64>, (Option<usize>, String)> {
    match v {
        Value::Array(a) => a
            .iter()
            .enumerate()
            .map(|(i, x)| num(x).map_err(|r| (Some(i), r)))
            .collect(),
        other => Err((None, type_error("an array of numbers", other))),
    }
}

/// The error of [`vector`] at the key being read (an entry as `[i]` below it).
pub(super) fn vector_error<E: de::Error>((i, reason): (Option<usize>, String)) -> E {
    match i {
        Some(i) => below(&format!("[{i}]"), reason),
        None => E::custom(reason),
    }
}

/// A finite number (`1` or `1.0`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Num(pub f64);

impl<'de> Deserialize<'de> for Num {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        num(&Value::deserialize(d)?)
            .map(Num)
            .map_err(de::Error::custom)
    }
}

/// [`Num`] as a field's `deserialize_with` (the field is an `f64`).
pub(super) fn de_num<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Num::deserialize(d).map(|n| n.0)
}

/// An optional [`Num`] as a field's `deserialize_with` (with `#[serde(default)]`: absent is
/// `None`).
pub(super) fn de_opt_num<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    Option::<Num>::deserialize(d).map(|o| o.map(|n| n.0))
}

/// A string.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Text(pub String);

impl<'de> Deserialize<'de> for Text {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match Value::deserialize(d)? {
            Value::String(s) => Ok(Text(s)),
            v => Err(de::Error::custom(type_error("a string", &v))),
        }
    }
}

/// `true` or `false`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Flag(pub bool);

impl<'de> Deserialize<'de> for Flag {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match Value::deserialize(d)? {
            Value::Boolean(b) => Ok(Flag(b)),
            v => Err(de::Error::custom(type_error("true or false", &v))),
        }
    }
}

/// An array of finite numbers.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Vector(pub Vec<f64>);

impl<'de> Deserialize<'de> for Vector {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        vector(&Value::deserialize(d)?)
            .map(Vector)
            .map_err(vector_error)
    }
}

/// A TOML table read as `T` (a `[section]`, an inline table): any other value is `expected a
/// table, got …`; errors inside name their key below this one.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Tbl<T>(pub T);

impl<'de, T: DeserializeOwned> Deserialize<'de> for Tbl<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = Value::deserialize(d)?;
        if !v.is_table() || is_datetime(&v) {
            return Err(de::Error::custom(type_error("a table", &v)));
        }
        from_value(v)
            .map(Tbl)
            .map_err(|(key, reason)| below(&key, reason))
    }
}

/// A table read as `T` with its unknown keys set aside, as the scenario reference orders its
/// errors: a bad value or a failed check of the table is reported before an unknown key, so
/// the first unknown key (in key order) is kept in `unknown` and raised by [`Section::finish`]
/// once the table's checks have passed. (`T` is a `deny_unknown_fields` schema: its refusal
/// is the trigger; the table is then read once more without the keys `T` does not declare.)
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Section<T> {
    /// The table's contents.
    pub value: T,
    /// The first unknown key (relative) and its message.
    unknown: Option<(String, String)>,
}

impl<T> Section<T> {
    /// The deferred unknown-key error of the table at `key`, if any.
    pub fn finish(&self, file: &str, key: &str) -> Result<(), crate::SimError> {
        match &self.unknown {
            None => Ok(()),
            Some((rel, reason)) => Err(crate::SimError::Scenario {
                file: file.to_string(),
                key: join(key, rel),
                reason: reason.clone(),
            }),
        }
    }
}

impl<'de, T: DeserializeOwned> Deserialize<'de> for Section<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = Value::deserialize(d)?;
        if is_datetime(&v) {
            return Err(de::Error::custom(type_error("a table", &v)));
        }
        let Value::Table(mut table) = v else {
            return Err(de::Error::custom(type_error("a table", &v)));
        };
        let relay = |(key, reason): (String, String)| below::<D::Error>(&key, reason);
        match from_value::<T>(Value::Table(table.clone())) {
            Ok(value) => Ok(Section {
                value,
                unknown: None,
            }),
            Err((key, reason))
                if reason.starts_with("unknown key (") && table.contains_key(&key) =>
            {
                let known = fields::<T>();
                table.retain(|k, _| known.contains(&k));
                let value = from_value::<T>(Value::Table(table)).map_err(relay)?;
                Ok(Section {
                    value,
                    unknown: Some((key, reason)),
                })
            }
            Err(e) => Err(relay(e)),
        }
    }
}

/// A value of type `T` read only when asked ([`Lazy::get`]): the schema declares the key and
/// its type, the table's `build` decides whether the key applies at all (a vehicle key on an
/// arm is refused as such, whatever its value) before its value is checked.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Lazy<T>(Value, std::marker::PhantomData<T>);

impl<'de, T> Deserialize<'de> for Lazy<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Ok(Lazy(Value::deserialize(d)?, std::marker::PhantomData))
    }
}

impl<T> Lazy<T> {
    /// The value as written, for a table whose schema another table chooses (`[truth]`: the
    /// plant family's, `super::truth::read`).
    pub fn into_value(self) -> Value {
        self.0
    }

    /// `expected a table, got …` naming `key` in `file` unless the value is a table.
    pub fn expect_table(&self, file: &str, key: &str) -> Result<(), crate::SimError> {
        if self.0.is_table() && !is_datetime(&self.0) {
            return Ok(());
        }
        Err(crate::SimError::Scenario {
            file: file.to_string(),
            key: key.to_string(),
            reason: type_error("a table", &self.0),
        })
    }
}

impl<T: DeserializeOwned> Lazy<T> {
    /// The value read as `T`; an error names `key` (the dotted key it was read from) and
    /// `file`.
    pub fn get(self, file: &str, key: &str) -> Result<T, crate::SimError> {
        from_value(self.0).map_err(|(rel, reason)| crate::SimError::Scenario {
            file: file.to_string(),
            key: join(key, &rel),
            reason,
        })
    }
}

/// An option chosen by name (`on_failure = "hold"`): the type's own `Deserialize` reads the
/// name, [`Choice::unknown`] words the refusal of any other.
pub(super) trait Choice: DeserializeOwned {
    /// The reason given for the unknown name `name`.
    fn unknown(name: &str) -> String;
}

/// A string naming a [`Choice`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Named<T>(pub T);

impl<'de, T: Choice> Deserialize<'de> for Named<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = Value::deserialize(d)?;
        let Value::String(s) = &v else {
            return Err(de::Error::custom(type_error("a string", &v)));
        };
        let name = de::value::StrDeserializer::<de::value::Error>::new(s);
        T::deserialize(name)
            .map(Named)
            .map_err(|_| de::Error::custom(T::unknown(s)))
    }
}

/// [`Named`] as a field's `deserialize_with` (the field is the choice itself).
pub(super) fn de_named<'de, D: Deserializer<'de>, T: Choice>(d: D) -> Result<T, D::Error> {
    Named::<T>::deserialize(d).map(|n| n.0)
}

/// The field names of the struct `T` as its derived `Deserialize` declares them (the keys of
/// a schema table, in declaration order); empty for a type that is not a struct.
pub(super) fn fields<T: DeserializeOwned>() -> &'static [&'static str] {
    struct Probe<'a>(&'a mut &'static [&'static str]);
    impl<'de> Deserializer<'de> for Probe<'_> {
        type Error = de::value::Error;
        fn deserialize_any<V: de::Visitor<'de>>(self, _: V) -> Result<V::Value, Self::Error> {
            Err(de::Error::custom("not a struct"))
        }
        fn deserialize_struct<V: de::Visitor<'de>>(
            self,
            _: &'static str,
            fields: &'static [&'static str],
            _: V,
        ) -> Result<V::Value, Self::Error> {
            *self.0 = fields;
            Err(de::Error::custom("probed"))
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes
            byte_buf option unit unit_struct newtype_struct seq tuple tuple_struct map enum
            identifier ignored_any
        }
    }
    let mut out: &'static [&'static str] = &[];
    let _ = T::deserialize(Probe(&mut out));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_join_as_the_reference_writes_them() {
        assert_eq!(join(".", "sim"), "sim");
        assert_eq!(join("controller", "Q[0]"), "controller.Q[0]");
        assert_eq!(join("controller.Q", "[1][2]"), "controller.Q[1][2]");
        assert_eq!(join("plant.lock", "j1"), "plant.lock.j1");
        assert_eq!(join("sim", ""), "sim");
    }

    #[test]
    fn serde_messages_are_worded_as_the_reference() {
        let (k, r) = locate(
            "sim.stepp",
            "unknown field `stepp`, expected one of `duration`, `step`",
        );
        assert_eq!(
            (k.as_str(), r.as_str()),
            ("sim.stepp", "unknown key (expected one of: duration, step)")
        );
        let (k, r) = locate("sim", "missing field `duration`");
        assert_eq!(
            (k.as_str(), r.as_str()),
            ("sim.duration", "missing required key")
        );
        let (k, r) = locate("controller.Q", &format!("{MARK}[2]{MARK}value is NaN"));
        assert_eq!(
            (k.as_str(), r.as_str()),
            ("controller.Q[2]", "value is NaN")
        );
    }

    #[test]
    fn leaves_refuse_wrong_types_with_the_toml_type_name() {
        let t: toml::Table =
            toml::from_str("a = \"x\"\nb = 1979-05-27T07:32:00Z\nc = [1, nan]").unwrap();
        let e = from_value::<Num>(t["a"].clone()).unwrap_err();
        assert_eq!(e.1, "expected a number, got string");
        // serde reads a datetime as a string: the wrapped form keeps its type.
        let mut b = t["b"].clone();
        wrap_datetimes(&mut b);
        let e = from_value::<Tbl<toml::Table>>(b.clone()).unwrap_err();
        assert_eq!(e.1, "expected a table, got datetime");
        let e = from_value::<Vector>(t["c"].clone()).unwrap_err();
        assert_eq!(
            e,
            (
                "[1]".into(),
                "value is NaN; only finite numbers are allowed".into()
            )
        );
    }
}
