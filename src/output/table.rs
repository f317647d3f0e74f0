//! Column-oriented tables written as Parquet (snappy), readable by pyarrow, polars and DuckDB.
//!
//! A [`Table`] is a list of named, typed columns of equal length plus key–value metadata (written
//! into the Parquet file's key–value metadata: provenance such as the wvb version, scenario and
//! records hashes, campaign seed and creation time). It is the one way wvb writes Parquet, so
//! every output file shares the same conventions: non-nullable columns, snappy, categorical text
//! columns ([`Column::Cat`]) stored as Arrow dictionaries (pandas reads them as `category`), and
//! an atomic write (temporary file, flush, rename).

use std::collections::BTreeMap;
use std::fs::File;
use std::path::Path;
use std::sync::Arc;

use arrow_array::types::Int32Type;
use arrow_array::{
    Array, ArrayRef, BooleanArray, DictionaryArray, Float64Array, Int32Array, RecordBatch,
    StringArray, UInt32Array, UInt64Array,
};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;

use crate::shared::fsio::{write_atomic_with, WriteError};

/// Errors of reading, writing and accessing tables.
#[derive(Debug, thiserror::Error)]
pub enum TableError {
    #[error(transparent)]
    Write(#[from] WriteError),
    #[error("cannot read {file}: {reason}")]
    Read { file: String, reason: String },
    #[error("column `{name}` has {got} rows, expected {expected}")]
    Ragged {
        name: String,
        got: usize,
        expected: usize,
    },
    #[error("column `{name}` is missing")]
    Missing { name: String },
    #[error("column `{name}` is {got}, expected {expected}")]
    WrongType {
        name: String,
        got: &'static str,
        expected: &'static str,
    },
    #[error("column `{name}` changes type ({a} vs {b})")]
    Mismatch {
        name: String,
        a: &'static str,
        b: &'static str,
    },
}

/// One typed column.
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    U32(Vec<u32>),
    U64(Vec<u64>),
    F64(Vec<f64>),
    /// Free text.
    Str(Vec<String>),
    /// Categorical text (few distinct values): stored as a dictionary.
    Cat(Vec<String>),
    Bool(Vec<bool>),
}

impl Column {
    pub fn len(&self) -> usize {
        match self {
            Column::U32(v) => v.len(),
            Column::U64(v) => v.len(),
            Column::F64(v) => v.len(),
            Column::Str(v) | Column::Cat(v) => v.len(),
            Column::Bool(v) => v.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The type's name in messages.
    pub fn kind(&self) -> &'static str {
        match self {
            Column::U32(_) => "u32",
            Column::U64(_) => "u64",
            Column::F64(_) => "f64",
            Column::Str(_) => "text",
            Column::Cat(_) => "categorical text",
            Column::Bool(_) => "bool",
        }
    }

    /// An empty column of the same type.
    pub fn empty_like(&self) -> Column {
        match self {
            Column::U32(_) => Column::U32(vec![]),
            Column::U64(_) => Column::U64(vec![]),
            Column::F64(_) => Column::F64(vec![]),
            Column::Str(_) => Column::Str(vec![]),
            Column::Cat(_) => Column::Cat(vec![]),
            Column::Bool(_) => Column::Bool(vec![]),
        }
    }

    /// Appends `more` (same type) to this column.
    pub fn extend(&mut self, name: &str, more: Column) -> Result<(), TableError> {
        let (a, b) = (self.kind(), more.kind());
        match (self, more) {
            (Column::U32(x), Column::U32(y)) => x.extend(y),
            (Column::U64(x), Column::U64(y)) => x.extend(y),
            (Column::F64(x), Column::F64(y)) => x.extend(y),
            (Column::Str(x), Column::Str(y)) | (Column::Cat(x), Column::Cat(y)) => x.extend(y),
            (Column::Bool(x), Column::Bool(y)) => x.extend(y),
            _ => {
                return Err(TableError::Mismatch {
                    name: name.into(),
                    a,
                    b,
                })
            }
        }
        Ok(())
    }

    /// The rows `order` of this column, in that order.
    pub fn pick(&self, order: &[usize]) -> Column {
        match self {
            Column::U32(v) => Column::U32(order.iter().map(|&i| v[i]).collect()),
            Column::U64(v) => Column::U64(order.iter().map(|&i| v[i]).collect()),
            Column::F64(v) => Column::F64(order.iter().map(|&i| v[i]).collect()),
            Column::Str(v) => Column::Str(order.iter().map(|&i| v[i].clone()).collect()),
            Column::Cat(v) => Column::Cat(order.iter().map(|&i| v[i].clone()).collect()),
            Column::Bool(v) => Column::Bool(order.iter().map(|&i| v[i]).collect()),
        }
    }

    fn data_type(&self) -> DataType {
        match self {
            Column::U32(_) => DataType::UInt32,
            Column::U64(_) => DataType::UInt64,
            Column::F64(_) => DataType::Float64,
            Column::Str(_) => DataType::Utf8,
            Column::Cat(_) => {
                DataType::Dictionary(Box::new(DataType::Int32), Box::new(DataType::Utf8))
            }
            Column::Bool(_) => DataType::Boolean,
        }
    }

    fn to_array(&self) -> ArrayRef {
        match self {
            Column::U32(v) => Arc::new(UInt32Array::from(v.clone())),
            Column::U64(v) => Arc::new(UInt64Array::from(v.clone())),
            Column::F64(v) => Arc::new(Float64Array::from(v.clone())),
            Column::Str(v) => Arc::new(StringArray::from(v.clone())),
            Column::Cat(v) => {
                // dictionary of the distinct values in order of first appearance
                let mut dict: Vec<&str> = Vec::new();
                let mut index: BTreeMap<&str, i32> = BTreeMap::new();
                let keys: Vec<i32> = v
                    .iter()
                    .map(|s| {
                        *index.entry(s.as_str()).or_insert_with(|| {
                            dict.push(s.as_str());
                            dict.len() as i32 - 1
                        })
                    })
                    .collect();
                Arc::new(
                    DictionaryArray::<Int32Type>::try_new(
                        Int32Array::from(keys),
                        Arc::new(StringArray::from(dict)),
                    )
                    .expect("keys index the dictionary"),
                )
            }
            Column::Bool(v) => Arc::new(BooleanArray::from(v.clone())),
        }
    }
}

/// Named columns of equal length and the file's key–value metadata.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    pub columns: Vec<(String, Column)>,
    /// Key–value metadata of the Parquet file (provenance).
    pub metadata: BTreeMap<String, String>,
}

impl Table {
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a column (builder style).
    pub fn with(mut self, name: &str, column: Column) -> Self {
        self.columns.push((name.to_string(), column));
        self
    }

    pub fn push(&mut self, name: &str, column: Column) {
        self.columns.push((name.to_string(), column));
    }

    pub fn n_rows(&self) -> usize {
        self.columns.first().map_or(0, |(_, c)| c.len())
    }

    pub fn column(&self, name: &str) -> Option<&Column> {
        self.columns.iter().find(|(n, _)| n == name).map(|(_, c)| c)
    }

    fn get(&self, name: &str) -> Result<&Column, TableError> {
        self.column(name)
            .ok_or_else(|| TableError::Missing { name: name.into() })
    }

    fn wrong(name: &str, c: &Column, expected: &'static str) -> TableError {
        TableError::WrongType {
            name: name.into(),
            got: c.kind(),
            expected,
        }
    }

    /// A float column.
    pub fn f64s(&self, name: &str) -> Result<&[f64], TableError> {
        match self.get(name)? {
            Column::F64(v) => Ok(v),
            c => Err(Self::wrong(name, c, "f64")),
        }
    }

    /// A u64 column.
    pub fn u64s(&self, name: &str) -> Result<&[u64], TableError> {
        match self.get(name)? {
            Column::U64(v) => Ok(v),
            c => Err(Self::wrong(name, c, "u64")),
        }
    }

    /// A u32 column.
    pub fn u32s(&self, name: &str) -> Result<&[u32], TableError> {
        match self.get(name)? {
            Column::U32(v) => Ok(v),
            c => Err(Self::wrong(name, c, "u32")),
        }
    }

    /// A text column (free or categorical).
    pub fn strs(&self, name: &str) -> Result<&[String], TableError> {
        match self.get(name)? {
            Column::Str(v) | Column::Cat(v) => Ok(v),
            c => Err(Self::wrong(name, c, "text")),
        }
    }

    /// A boolean column.
    pub fn bools(&self, name: &str) -> Result<&[bool], TableError> {
        match self.get(name)? {
            Column::Bool(v) => Ok(v),
            c => Err(Self::wrong(name, c, "bool")),
        }
    }

    /// Any numeric column as f64.
    pub fn numbers(&self, name: &str) -> Result<Vec<f64>, TableError> {
        match self.get(name)? {
            Column::F64(v) => Ok(v.clone()),
            Column::U32(v) => Ok(v.iter().map(|&x| x as f64).collect()),
            Column::U64(v) => Ok(v.iter().map(|&x| x as f64).collect()),
            c => Err(Self::wrong(name, c, "numeric")),
        }
    }

    /// The Arrow record batch of this table; fails if the columns differ in length.
    pub fn to_record_batch(&self) -> Result<RecordBatch, TableError> {
        let n = self.n_rows();
        for (name, c) in &self.columns {
            if c.len() != n {
                return Err(TableError::Ragged {
                    name: name.clone(),
                    got: c.len(),
                    expected: n,
                });
            }
        }
        let schema = Arc::new(Schema::new(
            self.columns
                .iter()
                .map(|(name, c)| Field::new(name, c.data_type(), false))
                .collect::<Vec<_>>(),
        ));
        let arrays = self.columns.iter().map(|(_, c)| c.to_array()).collect();
        RecordBatch::try_new(schema, arrays).map_err(|e| TableError::Read {
            file: "(in memory)".into(),
            reason: e.to_string(),
        })
    }

    /// Writes the table as one Parquet file, atomically (see [`crate::shared::fsio`]); the error
    /// names the file and the reason (disk full, read-only, …).
    pub fn write_parquet(&self, path: &Path) -> Result<(), TableError> {
        let batch = self.to_record_batch()?;
        let kv: Vec<KeyValue> = self
            .metadata
            .iter()
            .map(|(k, v)| KeyValue::new(k.clone(), v.clone()))
            .collect();
        let props = WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .set_key_value_metadata((!kv.is_empty()).then_some(kv))
            .build();
        write_atomic_with(path, |w| {
            let mut writer = ArrowWriter::try_new(w, batch.schema(), Some(props))?;
            writer.write(&batch)?;
            writer.close()?;
            Ok(())
        })?;
        Ok(())
    }
}

/// Provenance metadata for a table: `wvb_version`, `wvb_created` (UTC, RFC 3339) and the given
/// entries (e.g. `wvb_scenario_hash`, `wvb_campaign_seed`).
pub fn provenance(entries: &[(&str, String)]) -> BTreeMap<String, String> {
    let mut p = BTreeMap::new();
    p.insert("wvb_version".into(), env!("CARGO_PKG_VERSION").to_string());
    p.insert("wvb_created".into(), crate::shared::civil::utc_now());
    for (k, v) in entries {
        p.insert(k.to_string(), v.clone());
    }
    p
}

/// Reads a whole Parquet file back into a [`Table`], with its key–value metadata.
pub fn read_parquet(path: &Path) -> Result<Table, TableError> {
    let fail = |reason: String| TableError::Read {
        file: path.display().to_string(),
        reason,
    };
    let file = File::open(path).map_err(|e| fail(e.to_string()))?;
    let builder = ParquetRecordBatchReaderBuilder::try_new(file)
        .map_err(|e| fail(format!("not a Parquet file ({e})")))?;
    let mut table = Table::new();
    if let Some(kv) = builder.metadata().file_metadata().key_value_metadata() {
        for e in kv {
            if e.key != "ARROW:schema" {
                table
                    .metadata
                    .insert(e.key.clone(), e.value.clone().unwrap_or_default());
            }
        }
    }
    // columns from the schema, so a table without rows keeps its columns
    for field in builder.schema().fields() {
        let empty = match field.data_type() {
            DataType::UInt32 => Column::U32(vec![]),
            DataType::UInt64 => Column::U64(vec![]),
            DataType::Float64 => Column::F64(vec![]),
            DataType::Utf8 => Column::Str(vec![]),
            DataType::Dictionary(_, v) if **v == DataType::Utf8 => Column::Cat(vec![]),
            DataType::Boolean => Column::Bool(vec![]),
            other => {
                return Err(fail(format!(
                    "column `{}` has unsupported type {other}",
                    field.name()
                )))
            }
        };
        table.push(field.name(), empty);
    }
    let reader = builder.build().map_err(|e| fail(e.to_string()))?;
    for batch in reader {
        let batch = batch.map_err(|e| fail(e.to_string()))?;
        for (i, field) in batch.schema().fields().iter().enumerate() {
            let col = column_of(batch.column(i))
                .ok_or_else(|| fail(format!("column `{}` cannot be decoded", field.name())))?;
            match table.columns.iter_mut().find(|(n, _)| n == field.name()) {
                Some((name, existing)) => existing.extend(name, col)?,
                None => table.push(field.name(), col),
            }
        }
    }
    Ok(table)
}

fn column_of(a: &ArrayRef) -> Option<Column> {
    let any = a.as_any();
    Some(match a.data_type() {
        DataType::UInt32 => Column::U32(any.downcast_ref::<UInt32Array>()?.values().to_vec()),
        DataType::UInt64 => Column::U64(any.downcast_ref::<UInt64Array>()?.values().to_vec()),
        DataType::Float64 => Column::F64(any.downcast_ref::<Float64Array>()?.values().to_vec()),
        DataType::Utf8 => {
            let s = any.downcast_ref::<StringArray>()?;
            Column::Str((0..s.len()).map(|k| s.value(k).to_string()).collect())
        }
        DataType::Dictionary(_, _) => {
            let d = any.downcast_ref::<DictionaryArray<Int32Type>>()?;
            let values = d.values().as_any().downcast_ref::<StringArray>()?;
            Column::Cat(
                d.keys()
                    .values()
                    .iter()
                    .map(|&k| values.value(k as usize).to_string())
                    .collect(),
            )
        }
        DataType::Boolean => {
            let s = any.downcast_ref::<BooleanArray>()?;
            Column::Bool((0..s.len()).map(|k| s.value(k)).collect())
        }
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_with_categories_and_metadata() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.parquet");
        let mut t = Table::new()
            .with("a", Column::U32(vec![1, 2, 3]))
            .with("b", Column::F64(vec![0.5, -1.0, 2.0]))
            .with("c", Column::Str(vec!["x".into(), "y".into(), "x".into()]))
            .with("d", Column::Cat(vec!["m".into(), "nm".into(), "m".into()]));
        t.metadata.insert("wvb_version".into(), "0.1.0".into());
        t.write_parquet(&p).unwrap();
        let back = read_parquet(&p).unwrap();
        assert_eq!(back, t);
        assert_eq!(back.strs("d").unwrap()[1], "nm");
        assert!(matches!(back.f64s("c"), Err(TableError::WrongType { .. })));
        assert!(matches!(back.f64s("z"), Err(TableError::Missing { .. })));
        assert_eq!(back.numbers("a").unwrap(), vec![1.0, 2.0, 3.0]);
    }

    #[test]
    fn unequal_columns_rejected() {
        let t = Table::new()
            .with("a", Column::U32(vec![1]))
            .with("b", Column::F64(vec![]));
        assert!(t.to_record_batch().is_err());
    }
}
