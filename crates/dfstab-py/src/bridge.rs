//! The one bridge from the library's results to Python: a serde [`Serializer`] that builds Python
//! objects directly from any `Serialize` value (no JSON on the way).
//!
//! - A struct becomes an instance of the record class named after it
//!   (`dfstab._record.make(name, fields)`: read-only attributes with the serde field names,
//!   `repr`, `to_dict()`).
//! - A sequence of floats becomes a 1-d numpy array (`float64`), a sequence of equal-length
//!   sequences of floats a 2-d one; other sequences are lists, and tuples (pairs such as an
//!   interval `(lo, hi)` or a complex number `(re, im)`) stay tuples.
//! - Enums as serde's data model has them (as `serde_json` writes them): a unit variant is its
//!   name, an internally tagged one a record with its `kind`, an externally tagged one
//!   `{variant: value}`; maps are dicts; `None` and `()` are `None`.
//!
//! Numbers are the library's `f64`s, bit for bit, so a result equals the CLI's `--format json`
//! (which prints the shortest decimal that reads back to the same `f64`) to the last digit.
//!
//! `pythonize` (the PyO3 project's serde bridge) was the first choice; it is not used because its
//! struct hook must return a `collections.abc.Mapping` and its sequence hook a
//! `collections.abc.Sequence`, which neither attribute records nor numpy arrays are.

use std::fmt::Display;

use numpy::ndarray::Array2;
use numpy::IntoPyArray;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::sync::GILOnceCell;
use pyo3::types::{PyDict, PyList, PyTuple};
use pyo3::BoundObject;
use serde::ser::{self, Serialize};

/// `dfstab._record.make`, looked up once.
static MAKE: GILOnceCell<Py<PyAny>> = GILOnceCell::new();

/// The Python objects of a library result (see the module docs).
///
/// # Errors
///
/// A Python error while building the objects (out of memory, the record module missing).
pub fn to_py<'py, T: Serialize + ?Sized>(
    py: Python<'py>,
    value: &T,
) -> PyResult<Bound<'py, PyAny>> {
    value
        .serialize(Ser::new(py))
        .map_err(|e| e.0)?
        .into_object(py)
}

/// As [`to_py`], for a value (or a sequence of values) of the struct `name` whose fields serde
/// flattens (`#[serde(flatten)]` makes serde write the struct as a map, without its name): the
/// record is still of the class `name`.
///
/// # Errors
///
/// Those of [`to_py`].
pub fn to_py_named<'py, T: Serialize + ?Sized>(
    py: Python<'py>,
    value: &T,
    name: &'static str,
) -> PyResult<Bound<'py, PyAny>> {
    value
        .serialize(Ser {
            py,
            hint: Some(name),
        })
        .map_err(|e| e.0)?
        .into_object(py)
}

/// The struct a field holds where that struct has flattened fields, so that serde writes it as a
/// map without its name (the library's `VerifyRow`, `TimeSimResult` and `LoopOrbit`).
fn flattened_struct_of(field: &str) -> Option<&'static str> {
    match field {
        "row" => Some("VerifyRow"),
        "rows" => Some("VerifyRow"),
        "simulated" | "result" => Some("TimeSimResult"),
        "orbit" | "orbits" => Some("LoopOrbit"),
        _ => None,
    }
}

/// A Python error carried through serde.
#[derive(Debug)]
pub struct BridgeError(PyErr);

impl Display for BridgeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.0)
    }
}

impl std::error::Error for BridgeError {}

impl ser::Error for BridgeError {
    fn custom<T: Display>(msg: T) -> Self {
        BridgeError(PyRuntimeError::new_err(msg.to_string()))
    }
}

impl From<PyErr> for BridgeError {
    fn from(e: PyErr) -> Self {
        BridgeError(e)
    }
}

type Res<T> = Result<T, BridgeError>;

/// What one value serialised to: kept unbuilt while it may still join a numeric array.
enum Item<'py> {
    /// A float.
    Float(f64),
    /// A sequence of floats (a 1-d array unless it becomes a row of a 2-d one).
    Floats(Vec<f64>),
    /// Anything else, built.
    Obj(Bound<'py, PyAny>),
}

impl<'py> Item<'py> {
    fn into_object(self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(match self {
            Item::Float(x) => x.into_pyobject(py)?.into_any(),
            Item::Floats(v) => v.into_pyarray(py).into_any(),
            Item::Obj(o) => o,
        })
    }
}

/// Builds a value.
#[derive(Clone, Copy)]
struct Ser<'py> {
    py: Python<'py>,
    /// The name of the struct being written, when serde writes it as a map (see [`to_py_named`]).
    hint: Option<&'static str>,
}

impl<'py> Ser<'py> {
    /// A serializer for a value that is not a struct written as a map.
    fn new(py: Python<'py>) -> Self {
        Ser { py, hint: None }
    }

    /// A serializer for the value of the struct field `key` (named when it holds a struct with
    /// flattened fields, [`flattened_struct_of`]).
    fn for_field(py: Python<'py>, key: &str) -> Self {
        Ser {
            py,
            hint: flattened_struct_of(key),
        }
    }

    fn obj<T: IntoPyObject<'py>>(self, v: T) -> Res<Item<'py>>
    where
        T::Error: Into<PyErr>,
    {
        Ok(Item::Obj(
            v.into_pyobject(self.py)
                .map_err(Into::into)?
                .into_any()
                .into_bound(),
        ))
    }

    /// `{variant: value}` (an externally tagged variant, as `serde_json` writes it).
    fn tagged(self, variant: &str, value: Item<'py>) -> Res<Item<'py>> {
        let d = PyDict::new(self.py);
        d.set_item(variant, value.into_object(self.py)?)?;
        Ok(Item::Obj(d.into_any()))
    }
}

/// A sequence or tuple being built.
struct Seq<'py> {
    py: Python<'py>,
    /// The struct name its elements take when written as maps.
    hint: Option<&'static str>,
    items: Vec<Item<'py>>,
    tuple: bool,
    /// For a tuple variant: its name.
    variant: Option<&'static str>,
}

impl<'py> Seq<'py> {
    fn new(py: Python<'py>, len: Option<usize>, tuple: bool) -> Self {
        Seq {
            py,
            hint: None,
            items: Vec::with_capacity(len.unwrap_or(0)),
            tuple,
            variant: None,
        }
    }

    fn push<T: Serialize + ?Sized>(&mut self, v: &T) -> Res<()> {
        self.items.push(v.serialize(Ser {
            py: self.py,
            hint: self.hint,
        })?);
        Ok(())
    }

    /// Floats as an array, rows of floats of one length as a 2-d array, else a list or tuple.
    fn finish(self) -> Res<Item<'py>> {
        let py = self.py;
        let numeric = !self.tuple && !self.items.is_empty();
        let item = if numeric && self.items.iter().all(|i| matches!(i, Item::Float(_))) {
            Item::Floats(
                self.items
                    .iter()
                    .map(|i| match i {
                        Item::Float(x) => *x,
                        _ => f64::NAN,
                    })
                    .collect(),
            )
        } else if let Some(a) = rows(&self.items).filter(|_| numeric) {
            Item::Obj(a.into_pyarray(py).into_any())
        } else {
            let objs = self
                .items
                .into_iter()
                .map(|i| i.into_object(py))
                .collect::<PyResult<Vec<_>>>()?;
            if self.tuple {
                Item::Obj(PyTuple::new(py, objs)?.into_any())
            } else {
                Item::Obj(PyList::new(py, objs)?.into_any())
            }
        };
        match self.variant {
            Some(v) => Ser::new(py).tagged(v, item),
            None => Ok(item),
        }
    }
}

/// The 2-d array of `items` when each is a sequence of floats of one common length.
fn rows(items: &[Item<'_>]) -> Option<Array2<f64>> {
    let width = match items.first() {
        Some(Item::Floats(r)) => r.len(),
        _ => return None,
    };
    let mut flat = Vec::with_capacity(items.len() * width);
    for i in items {
        match i {
            Item::Floats(r) if r.len() == width => flat.extend_from_slice(r),
            _ => return None,
        }
    }
    Array2::from_shape_vec((items.len(), width), flat).ok()
}

/// A map being built.
struct Map<'py> {
    py: Python<'py>,
    /// The struct it is, when serde writes a struct with flattened fields as a map.
    name: Option<&'static str>,
    dict: Bound<'py, PyDict>,
    key: Option<Bound<'py, PyAny>>,
}

/// A struct being built (a record), or a struct variant (`{variant: record}`).
struct Record<'py> {
    py: Python<'py>,
    name: &'static str,
    fields: Bound<'py, PyDict>,
    variant: bool,
}

impl<'py> Record<'py> {
    fn new(py: Python<'py>, name: &'static str, variant: bool) -> Self {
        Record {
            py,
            name,
            fields: PyDict::new(py),
            variant,
        }
    }

    fn finish(self) -> Res<Item<'py>> {
        let py = self.py;
        let make = MAKE.get_or_try_init(py, || -> PyResult<Py<PyAny>> {
            Ok(py.import("dfstab._record")?.getattr("make")?.unbind())
        })?;
        let rec = make.bind(py).call1((self.name, self.fields))?;
        if self.variant {
            Ser::new(py).tagged(self.name, Item::Obj(rec))
        } else {
            Ok(Item::Obj(rec))
        }
    }
}

impl<'py> ser::Serializer for Ser<'py> {
    type Ok = Item<'py>;
    type Error = BridgeError;
    type SerializeSeq = Seq<'py>;
    type SerializeTuple = Seq<'py>;
    type SerializeTupleStruct = Seq<'py>;
    type SerializeTupleVariant = Seq<'py>;
    type SerializeMap = Map<'py>;
    type SerializeStruct = Record<'py>;
    type SerializeStructVariant = Record<'py>;

    fn serialize_bool(self, v: bool) -> Res<Item<'py>> {
        self.obj(v)
    }
    fn serialize_i8(self, v: i8) -> Res<Item<'py>> {
        self.obj(v)
    }
    fn serialize_i16(self, v: i16) -> Res<Item<'py>> {
        self.obj(v)
    }
    fn serialize_i32(self, v: i32) -> Res<Item<'py>> {
        self.obj(v)
    }
    fn serialize_i64(self, v: i64) -> Res<Item<'py>> {
        self.obj(v)
    }
    fn serialize_u8(self, v: u8) -> Res<Item<'py>> {
        self.obj(v)
    }
    fn serialize_u16(self, v: u16) -> Res<Item<'py>> {
        self.obj(v)
    }
    fn serialize_u32(self, v: u32) -> Res<Item<'py>> {
        self.obj(v)
    }
    fn serialize_u64(self, v: u64) -> Res<Item<'py>> {
        self.obj(v)
    }
    fn serialize_f32(self, v: f32) -> Res<Item<'py>> {
        Ok(Item::Float(f64::from(v)))
    }
    fn serialize_f64(self, v: f64) -> Res<Item<'py>> {
        Ok(Item::Float(v))
    }
    fn serialize_char(self, v: char) -> Res<Item<'py>> {
        self.obj(v.to_string())
    }
    fn serialize_str(self, v: &str) -> Res<Item<'py>> {
        self.obj(v)
    }
    fn serialize_bytes(self, v: &[u8]) -> Res<Item<'py>> {
        self.obj(v)
    }
    fn serialize_none(self) -> Res<Item<'py>> {
        Ok(Item::Obj(self.py.None().into_bound(self.py)))
    }
    fn serialize_some<T: Serialize + ?Sized>(self, value: &T) -> Res<Item<'py>> {
        value.serialize(self)
    }
    fn serialize_unit(self) -> Res<Item<'py>> {
        self.serialize_none()
    }
    fn serialize_unit_struct(self, _name: &'static str) -> Res<Item<'py>> {
        self.serialize_none()
    }
    fn serialize_unit_variant(
        self,
        _name: &'static str,
        _index: u32,
        variant: &'static str,
    ) -> Res<Item<'py>> {
        self.obj(variant)
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        _name: &'static str,
        value: &T,
    ) -> Res<Item<'py>> {
        value.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _name: &'static str,
        _index: u32,
        variant: &'static str,
        value: &T,
    ) -> Res<Item<'py>> {
        let v = value.serialize(self)?;
        self.tagged(variant, v)
    }
    fn serialize_seq(self, len: Option<usize>) -> Res<Seq<'py>> {
        let mut seq = Seq::new(self.py, len, false);
        seq.hint = self.hint;
        Ok(seq)
    }
    fn serialize_tuple(self, len: usize) -> Res<Seq<'py>> {
        Ok(Seq::new(self.py, Some(len), true))
    }
    fn serialize_tuple_struct(self, _name: &'static str, len: usize) -> Res<Seq<'py>> {
        Ok(Seq::new(self.py, Some(len), true))
    }
    fn serialize_tuple_variant(
        self,
        _name: &'static str,
        _index: u32,
        variant: &'static str,
        len: usize,
    ) -> Res<Seq<'py>> {
        let mut s = Seq::new(self.py, Some(len), false);
        s.variant = Some(variant);
        Ok(s)
    }
    fn serialize_map(self, len: Option<usize>) -> Res<Map<'py>> {
        Ok(Map {
            py: self.py,
            // serde writes a struct with flattened fields as a map of unknown length; a real
            // map (`BTreeMap`, `HashMap`) gives its length and stays a dict.
            name: if len.is_none() { self.hint } else { None },
            dict: PyDict::new(self.py),
            key: None,
        })
    }
    fn serialize_struct(self, name: &'static str, _len: usize) -> Res<Record<'py>> {
        Ok(Record::new(self.py, name, false))
    }
    fn serialize_struct_variant(
        self,
        _name: &'static str,
        _index: u32,
        variant: &'static str,
        _len: usize,
    ) -> Res<Record<'py>> {
        Ok(Record::new(self.py, variant, true))
    }
}

impl<'py> ser::SerializeSeq for Seq<'py> {
    type Ok = Item<'py>;
    type Error = BridgeError;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> Res<()> {
        self.push(v)
    }
    fn end(self) -> Res<Item<'py>> {
        self.finish()
    }
}

impl<'py> ser::SerializeTuple for Seq<'py> {
    type Ok = Item<'py>;
    type Error = BridgeError;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> Res<()> {
        self.push(v)
    }
    fn end(self) -> Res<Item<'py>> {
        self.finish()
    }
}

impl<'py> ser::SerializeTupleStruct for Seq<'py> {
    type Ok = Item<'py>;
    type Error = BridgeError;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, v: &T) -> Res<()> {
        self.push(v)
    }
    fn end(self) -> Res<Item<'py>> {
        self.finish()
    }
}

impl<'py> ser::SerializeTupleVariant for Seq<'py> {
    type Ok = Item<'py>;
    type Error = BridgeError;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, v: &T) -> Res<()> {
        self.push(v)
    }
    fn end(self) -> Res<Item<'py>> {
        self.finish()
    }
}

impl<'py> ser::SerializeMap for Map<'py> {
    type Ok = Item<'py>;
    type Error = BridgeError;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, k: &T) -> Res<()> {
        self.key = Some(k.serialize(Ser::new(self.py))?.into_object(self.py)?);
        Ok(())
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, v: &T) -> Res<()> {
        let key = self
            .key
            .take()
            .ok_or_else(|| <BridgeError as ser::Error>::custom("a map value without its key"))?;
        // The fields of a struct written as a map (flattened) are struct fields; a real map's
        // values are plain values.
        let ser = match self.name.and_then(|_| key.extract::<String>().ok()) {
            Some(k) => Ser::for_field(self.py, &k),
            None => Ser::new(self.py),
        };
        let value = v.serialize(ser)?.into_object(self.py)?;
        self.dict.set_item(key, value)?;
        Ok(())
    }
    fn end(self) -> Res<Item<'py>> {
        match self.name {
            // A struct with flattened fields: its record, as for any struct.
            Some(name) => Record {
                py: self.py,
                name,
                fields: self.dict,
                variant: false,
            }
            .finish(),
            None => Ok(Item::Obj(self.dict.into_any())),
        }
    }
}

impl<'py> ser::SerializeStruct for Record<'py> {
    type Ok = Item<'py>;
    type Error = BridgeError;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, key: &'static str, v: &T) -> Res<()> {
        let value = v
            .serialize(Ser::for_field(self.py, key))?
            .into_object(self.py)?;
        self.fields.set_item(key, value)?;
        Ok(())
    }
    fn end(self) -> Res<Item<'py>> {
        self.finish()
    }
}

impl<'py> ser::SerializeStructVariant for Record<'py> {
    type Ok = Item<'py>;
    type Error = BridgeError;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, key: &'static str, v: &T) -> Res<()> {
        ser::SerializeStruct::serialize_field(self, key, v)
    }
    fn end(self) -> Res<Item<'py>> {
        self.finish()
    }
}
