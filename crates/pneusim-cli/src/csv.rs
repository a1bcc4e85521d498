//! CSV output of a trace (MODEL.md §8): a header row, then one row per sample, SI units.

use std::io::Write;
use std::path::Path;

use pneusim_core::trace::Trace;

/// Writes `trace` as CSV to `path`, through a temporary file renamed into place so that a
/// failure never leaves a partial file behind.
pub fn write_trace(path: &Path, trace: &Trace) -> std::io::Result<()> {
    let tmp = path.with_extension("csv.tmp");
    let result = write_to(&tmp, trace).and_then(|()| std::fs::rename(&tmp, path));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

fn write_to(path: &Path, trace: &Trace) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    let header: Vec<&str> = trace.columns.iter().map(|c| c.name).collect();
    writeln!(w, "{}", header.join(","))?;
    format_rows(&mut w, trace)?;
    w.into_inner().map_err(|e| e.into_error())?.sync_all()
}

/// Writes the data rows; numbers in Rust's shortest round-trip form.
pub fn format_rows(w: &mut impl Write, trace: &Trace) -> std::io::Result<()> {
    for i in 0..trace.len() {
        for (j, c) in trace.columns.iter().enumerate() {
            if j > 0 {
                w.write_all(b",")?;
            }
            write!(w, "{}", c.values[i])?;
        }
        w.write_all(b"\n")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_and_rows() {
        let mut t = Trace::with_columns(&Trace::BASE_COLUMNS, 2);
        t.push_row(&[0.0, 0.0, 0.0, 1e5, 6e5, -245.4]);
        t.push_row(&[1e-4, 1e-7, 0.5, 1.5e5, 5.5e5, -196.35]);
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.csv");
        write_trace(&p, &t).unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        assert_eq!(
            text,
            "t,x,v,p1,p2,force\n0,0,0,100000,600000,-245.4\n0.0001,0.0000001,0.5,150000,550000,-196.35\n"
        );
        assert!(!dir.path().join("a.csv.tmp").exists());
    }
}
