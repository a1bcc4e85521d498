//! Sampled output of a run: named columns of equal length (MODEL.md §8).

/// One output column.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// CSV header name, e.g. "p1".
    pub name: &'static str,
    /// SI unit, e.g. "Pa".
    pub unit: &'static str,
    pub values: Vec<f64>,
}

/// Samples at t_k = k·Δ. The first six columns are always `t,x,v,p1,p2,force` in
/// s, m, m/s, Pa, Pa, N; further columns may follow.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trace {
    pub columns: Vec<Column>,
}

impl Trace {
    /// The names and units of the first six columns.
    pub const BASE_COLUMNS: [(&'static str, &'static str); 6] =
        [("t", "s"), ("x", "m"), ("v", "m/s"), ("p1", "Pa"), ("p2", "Pa"), ("force", "N")];

    /// An empty trace with the given columns, room reserved for `capacity` samples.
    pub fn with_columns(columns: &[(&'static str, &'static str)], capacity: usize) -> Trace {
        Trace {
            columns: columns
                .iter()
                .map(|&(name, unit)| Column { name, unit, values: Vec::with_capacity(capacity) })
                .collect(),
        }
    }

    /// The values of the column called `name`.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns.iter().find(|c| c.name == name).map(|c| c.values.as_slice())
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, |c| c.values.len())
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Appends one sample; `row` holds one value per column, in column order.
    pub fn push_row(&mut self, row: &[f64]) {
        debug_assert_eq!(row.len(), self.columns.len());
        for (c, &v) in self.columns.iter_mut().zip(row) {
            c.values.push(v);
        }
    }
}
