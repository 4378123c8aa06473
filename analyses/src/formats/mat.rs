//! MATLAB level-5 MAT files: two-dimensional numeric arrays.
//!
//! Reading uses the `matfile` crate (level 5 and 7, compressed or not; every numeric class
//! converted to f64). Writing produces an uncompressed level-5 file of double matrices
//! (MATLAB's `save -v6` layout: a 128-byte header, then one `miMATRIX` element per
//! array with array flags, dimensions, name and the column-major real and imaginary
//! parts), which MATLAB, scipy.io.loadmat and the reader here load back.

use super::FormatError;

/// A two-dimensional numeric array.
#[derive(Debug, Clone, PartialEq)]
pub struct MatArray {
    /// Variable name.
    pub name: String,
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// Real part, column-major.
    pub re: Vec<f64>,
    /// Imaginary part, column-major (complex arrays).
    pub im: Option<Vec<f64>>,
}

fn to_f64(d: &matfile::NumericData) -> (Vec<f64>, Option<Vec<f64>>) {
    use matfile::NumericData as N;
    macro_rules! conv {
        ($r:expr, $i:expr) => {
            (
                $r.iter().map(|x| *x as f64).collect(),
                $i.as_ref().map(|v| v.iter().map(|x| *x as f64).collect()),
            )
        };
    }
    match d {
        N::Int8 { real, imag } => conv!(real, imag),
        N::UInt8 { real, imag } => conv!(real, imag),
        N::Int16 { real, imag } => conv!(real, imag),
        N::UInt16 { real, imag } => conv!(real, imag),
        N::Int32 { real, imag } => conv!(real, imag),
        N::UInt32 { real, imag } => conv!(real, imag),
        N::Int64 { real, imag } => conv!(real, imag),
        N::UInt64 { real, imag } => conv!(real, imag),
        N::Single { real, imag } => conv!(real, imag),
        N::Double { real, imag } => conv!(real, imag),
    }
}

/// Reads the numeric arrays of a MAT file (other classes are skipped, as the crate does).
pub fn read(bytes: &[u8], file: &str) -> Result<Vec<MatArray>, FormatError> {
    if bytes.len() < 128 {
        return Err(FormatError::new(
            file,
            "header",
            format!("{} bytes", bytes.len()),
            "a level-5 MAT file starts with a 128-byte header",
        ));
    }
    if bytes.starts_with(b"\x89HDF") || bytes[..128].windows(7).any(|w| w == b"MATLAB 7.3") {
        return Err(FormatError::new(
            file,
            "header",
            "MAT 7.3 (HDF5)",
            "not supported: save with `save -v7` or `-v6`",
        ));
    }
    // The crate can panic on some corrupt inputs; a corrupt file is bad input, not a crash.
    let parsed = std::panic::catch_unwind(|| matfile::MatFile::parse(bytes));
    let mf = match parsed {
        Ok(Ok(m)) => m,
        Ok(Err(e)) => {
            return Err(FormatError::new(
                file,
                "data",
                "MAT",
                format!("not a readable level-5 MAT file: {e:?}"),
            ));
        }
        Err(_) => {
            return Err(FormatError::new(
                file,
                "data",
                "MAT",
                "corrupt MAT file (the reader could not parse it)",
            ));
        }
    };
    let mut out = Vec::new();
    for a in mf.arrays() {
        let size = a.size();
        if size.len() != 2 {
            return Err(FormatError::new(
                file,
                format!("variable {}", a.name()),
                format!("{} dimensions", size.len()),
                "only two-dimensional arrays are used",
            ));
        }
        // Dimensions are stored as int32: a negative one arrives as a huge usize. Both must
        // fit i32 and their product the data (checked below); an empty array with a huge
        // dimension (0 × 2^64 − 2^31) would make every loop over columns endless.
        if size.iter().any(|d| *d > i32::MAX as usize) || size[0].checked_mul(size[1]).is_none() {
            return Err(FormatError::new(
                file,
                format!("variable {}", a.name()),
                format!(
                    "dimensions {:?}",
                    size.iter().map(|d| *d as i64 as i32).collect::<Vec<_>>()
                ),
                "negative or beyond 2^31 − 1",
            ));
        }
        let (re, im) = to_f64(a.data());
        if re.len() != size[0] * size[1] || im.as_ref().is_some_and(|v| v.len() != re.len()) {
            return Err(FormatError::new(
                file,
                format!("variable {}", a.name()),
                format!("{}×{}", size[0], size[1]),
                "the data length does not match the dimensions",
            ));
        }
        if re.iter().chain(im.iter().flatten()).any(|v| !v.is_finite()) {
            return Err(FormatError::new(
                file,
                format!("variable {}", a.name()),
                "values",
                "NaN or Inf entries",
            ));
        }
        out.push(MatArray {
            name: a.name().to_string(),
            rows: size[0],
            cols: size[1],
            re,
            im,
        });
    }
    Ok(out)
}

fn tag(out: &mut Vec<u8>, ty: u32, len: usize) {
    out.extend_from_slice(&ty.to_le_bytes());
    out.extend_from_slice(&(len as u32).to_le_bytes());
}

fn pad8(out: &mut Vec<u8>) {
    while !out.len().is_multiple_of(8) {
        out.push(0);
    }
}

/// Writes double matrices as an uncompressed level-5 MAT file (little-endian).
pub fn write(arrays: &[MatArray]) -> Vec<u8> {
    let mut out = Vec::new();
    let text = format!("MATLAB 5.0 MAT-file, written by acoss {}", env!("CARGO_PKG_VERSION"));
    let mut head = text.into_bytes();
    head.resize(116, b' ');
    out.extend_from_slice(&head);
    out.extend_from_slice(&[0u8; 8]); // subsystem data offset
    out.extend_from_slice(&0x0100u16.to_le_bytes());
    out.extend_from_slice(b"IM");
    const MI_INT8: u32 = 1;
    const MI_INT32: u32 = 5;
    const MI_UINT32: u32 = 6;
    const MI_DOUBLE: u32 = 9;
    const MI_MATRIX: u32 = 14;
    const MX_DOUBLE: u32 = 6;
    for a in arrays {
        let mut body = Vec::new();
        // Array flags: class double, complex bit.
        tag(&mut body, MI_UINT32, 8);
        let flags = MX_DOUBLE | if a.im.is_some() { 0x0800 } else { 0 };
        body.extend_from_slice(&flags.to_le_bytes());
        body.extend_from_slice(&0u32.to_le_bytes());
        // Dimensions.
        tag(&mut body, MI_INT32, 8);
        body.extend_from_slice(&(a.rows as i32).to_le_bytes());
        body.extend_from_slice(&(a.cols as i32).to_le_bytes());
        // Name.
        let name = a.name.as_bytes();
        tag(&mut body, MI_INT8, name.len());
        body.extend_from_slice(name);
        pad8(&mut body);
        // Real and imaginary parts.
        for part in std::iter::once(&a.re).chain(a.im.iter()) {
            tag(&mut body, MI_DOUBLE, 8 * part.len());
            for v in part {
                body.extend_from_slice(&v.to_le_bytes());
            }
            pad8(&mut body);
        }
        tag(&mut out, MI_MATRIX, body.len());
        out.extend_from_slice(&body);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn write_then_read_back() {
        let arrays = vec![
            MatArray {
                name: "A".into(),
                rows: 2,
                cols: 3,
                re: vec![1.0, -2.0, 3.5, 0.0, 1e-300, 7.0],
                im: None,
            },
            MatArray {
                name: "K".into(),
                rows: 1,
                cols: 2,
                re: vec![1.0, 2.0],
                im: Some(vec![-1.0, 0.5]),
            },
        ];
        let bytes = write(&arrays);
        let back = read(&bytes, "t.mat").unwrap();
        assert_eq!(back, arrays);
        for cut in [0, 100, 130, 150, bytes.len() - 3] {
            let _ = read(&bytes[..cut], "cut.mat");
        }
    }
}
