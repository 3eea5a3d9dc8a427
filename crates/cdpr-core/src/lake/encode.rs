//! Parquet encoding into memory with the columns of each row group encoded in parallel
//! (rayon), and the column layouts (encodings, compression) of the lake's tables.
//!
//! The bytes do not depend on the thread count: every column chunk is encoded by one task
//! and the chunks are appended in schema order.
use arrow::array::RecordBatch;
use arrow::datatypes::SchemaRef;
use parquet::arrow::ArrowWriter;
use parquet::arrow::arrow_writer::{ArrowColumnChunk, compute_leaves};
use parquet::basic::{Compression, Encoding};
use parquet::errors::ParquetError;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::{EnabledStatistics, WriterProperties, WriterPropertiesBuilder};
use parquet::schema::types::ColumnPath;
use rayon::prelude::*;

/// How the poses table is stored: the float value columns, the integer id columns
/// (`job_id`, `ix`, `iy`, `iz`) and compression; `x`, `y`, `z` and `status` are always
/// dictionary-encoded (they repeat few values).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PosesLayout {
    /// PLAIN or BYTE_STREAM_SPLIT for the float columns.
    pub floats: Encoding,
    /// Dictionary for the float columns too (parquet's default; falls back to `floats`
    /// once the dictionary outgrows its page).
    pub float_dictionary: bool,
    /// `job_id`, `ix`, `iy` (and `iz`) DELTA_BINARY_PACKED (runs and steps of one) instead
    /// of dictionary-encoded.
    pub delta_ids: bool,
    /// Min / max statistics of the float value columns (the other columns: per page).
    pub value_statistics: EnabledStatistics,
    pub compression: Compression,
}

impl PosesLayout {
    /// What sweeps write (chosen from `cargo bench --bench sweep -- poses_writer`, see the
    /// README's Performance section): plain floats, no float dictionary, delta ids, Snappy.
    pub const CHOSEN: PosesLayout = PosesLayout {
        floats: Encoding::PLAIN,
        float_dictionary: false,
        delta_ids: true,
        value_statistics: EnabledStatistics::Page,
        compression: Compression::SNAPPY,
    };
    /// Parquet's defaults with Snappy: what sweeps wrote before (dictionary everywhere).
    pub const DEFAULT: PosesLayout = PosesLayout {
        floats: Encoding::PLAIN,
        float_dictionary: true,
        delta_ids: false,
        value_statistics: EnabledStatistics::Page,
        compression: Compression::SNAPPY,
    };
}

/// The poses tables' integer id columns (see [`PosesLayout::delta_ids`]; `iz`: poses.v2).
const POSES_ID_COLUMNS: [&str; 4] = ["job_id", "ix", "iy", "iz"];
/// Columns of the poses tables that are dictionary-encoded whatever the layout (`z`:
/// poses.v2).
const POSES_DICT_COLUMNS: [&str; 4] = ["x", "y", "z", "status"];

/// Writer properties of the poses table for `layout` (without key-value metadata).
pub fn poses_properties(layout: PosesLayout) -> WriterPropertiesBuilder {
    let mut b = WriterProperties::builder()
        .set_compression(layout.compression)
        .set_dictionary_enabled(layout.float_dictionary)
        .set_encoding(layout.floats)
        .set_statistics_enabled(layout.value_statistics);
    for c in POSES_ID_COLUMNS.iter().chain(&POSES_DICT_COLUMNS) {
        let path = ColumnPath::from(*c);
        let delta = layout.delta_ids && POSES_ID_COLUMNS.contains(c);
        b = b
            .set_column_dictionary_enabled(path.clone(), !delta)
            .set_column_statistics_enabled(path.clone(), EnabledStatistics::Page)
            .set_column_encoding(
                path,
                if delta {
                    Encoding::DELTA_BINARY_PACKED
                } else {
                    Encoding::PLAIN
                },
            );
    }
    // The interference findings (poses.v3; a list's leaf is `<name>.list.item`): few
    // distinct strings, dictionary-encoded with a PLAIN fallback whatever `floats` is.
    let findings = ColumnPath::from(vec!["interference".into(), "list".into(), "item".into()]);
    b.set_column_dictionary_enabled(findings.clone(), true)
        .set_column_encoding(findings, Encoding::PLAIN)
}

/// Columns of the jobs table that repeat few values per file (the swept parameters, the
/// layout, the counts and areas of small grids): dictionary-encoded. `job_id` is a run of
/// consecutive ids (delta-encoded); the index statistics are nearly all distinct (plain:
/// a dictionary would be built and then abandoned for every file).
const JOBS_DICT_COLUMNS: [&str; 17] = [
    "kind",
    "n_cables",
    "anchor_x",
    "anchor_y",
    "rail_at",
    "phi_deg",
    "fx",
    "fy",
    "mz",
    "failure",
    "grid_points",
    "cell_area",
    "feasible_count",
    "map_count",
    "req_count",
    "area",
    "area_req",
];

/// Writer properties of the jobs table (without key-value metadata): Snappy, see
/// [`JOBS_DICT_COLUMNS`].
pub fn jobs_properties() -> WriterPropertiesBuilder {
    let mut b = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_dictionary_enabled(false)
        .set_encoding(Encoding::PLAIN)
        .set_column_encoding(ColumnPath::from("job_id"), Encoding::DELTA_BINARY_PACKED);
    for c in JOBS_DICT_COLUMNS {
        // A list column's leaf is `<name>.list.item`.
        for path in [
            ColumnPath::from(c),
            ColumnPath::from(vec![c.into(), "list".into(), "item".into()]),
        ] {
            b = b.set_column_dictionary_enabled(path, true);
        }
    }
    b
}

/// Encodes `batches` (all of `schema`) into the bytes of one Parquet file: row groups of
/// up to `row_group_rows` rows (whole batches; a batch longer than that is a row group of
/// its own), each row group's columns encoded in parallel on the current rayon pool.
pub fn encode_parallel(
    schema: SchemaRef,
    batches: &[RecordBatch],
    props: WriterPropertiesBuilder,
    metadata: &[(String, String)],
    row_group_rows: usize,
) -> Result<Vec<u8>, ParquetError> {
    let kv = metadata
        .iter()
        .map(|(k, v)| KeyValue::new(k.clone(), v.clone()))
        .collect();
    let props = props.set_key_value_metadata(Some(kv)).build();
    // ArrowWriter embeds the Arrow schema in the footer as readers expect; its lower-level
    // parts then let each column be encoded on its own task.
    let w = ArrowWriter::try_new(Vec::new(), schema.clone(), Some(props))?;
    let (mut file, factory) = w.into_serialized_writer()?;
    let mut groups: Vec<&[RecordBatch]> = Vec::new();
    let (mut start, mut rows) = (0, 0);
    for (i, b) in batches.iter().enumerate() {
        if rows > 0 && rows + b.num_rows() > row_group_rows {
            groups.push(&batches[start..i]);
            (start, rows) = (i, 0);
        }
        rows += b.num_rows();
    }
    if rows > 0 {
        groups.push(&batches[start..]);
    }
    for (g, group) in groups.into_iter().enumerate() {
        let writers = factory.create_column_writers(g)?;
        // Leaf writers follow the schema's fields in order; a list field has one leaf.
        let mut writers = writers.into_iter();
        let jobs: Vec<_> = schema
            .fields()
            .iter()
            .enumerate()
            .map(|(f, field)| {
                let ws: Vec<_> = writers
                    .by_ref()
                    .take(leaf_count(field.data_type()))
                    .collect();
                (f, field.clone(), ws)
            })
            .collect();
        let chunks: Vec<Vec<ArrowColumnChunk>> = jobs
            .into_par_iter()
            .map(|(f, field, mut ws)| {
                for b in group {
                    let leaves = compute_leaves(&field, b.column(f))?;
                    for (w, l) in ws.iter_mut().zip(&leaves) {
                        w.write(l)?;
                    }
                }
                ws.into_iter().map(|w| w.close()).collect()
            })
            .collect::<Result<_, ParquetError>>()?;
        let mut rg = file.next_row_group()?;
        for c in chunks.into_iter().flatten() {
            c.append_to_row_group(&mut rg)?;
        }
        rg.close()?;
    }
    file.into_inner()
}

/// Parquet leaf columns of an Arrow type (the lake's schemas nest lists and structs only).
fn leaf_count(t: &arrow::datatypes::DataType) -> usize {
    use arrow::datatypes::DataType::*;
    match t {
        List(f) | LargeList(f) | FixedSizeList(f, _) => leaf_count(f.data_type()),
        Struct(fs) => fs.iter().map(|f| leaf_count(f.data_type())).sum(),
        _ => 1,
    }
}
