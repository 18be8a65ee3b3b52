//! A minimal `.npy` / `.npz` writer and reader, enough for numpy to open our datasets and for
//! us to read them back.
//!
//! `.npy` follows the NPY format version 1.0
//! (<https://numpy.org/doc/stable/reference/generated/numpy.lib.format.html>): the magic
//! `\x93NUMPY`, version bytes `1 0`, a little-endian `u16` header length, then an ASCII
//! Python-dict header `{'descr': '<i4', 'fortran_order': False, 'shape': (3, 40), }` padded with
//! spaces and ended by `\n` so that the data starts at a multiple of 64 bytes, then the raw
//! little-endian data in C order. `.npz` is a zip archive of such files named `NAME.npy` (what
//! `np.savez` / `np.savez_compressed` write), stored or deflated. The writer builds the zip
//! itself so that a member's data can arrive as [`Piece`]s compressed in parallel elsewhere;
//! the reader uses the `zip` crate.
//!
//! The reader parses exactly the headers this writer emits (and numpy's own for the same
//! dtypes, version 1.0 or 2.0); it is not a general NPY parser (no structured dtypes, no
//! Fortran order).
//!
//! ```
//! use fnav_tasks::npz::{Compression, NpzReader, NpzWriter};
//! let mut w = NpzWriter::new(Vec::new(), Compression::Deflate(6));
//! w.add("counts", &[2, 3], &[1i32, 2, 3, 4, 5, 6])?;
//! let bytes = w.finish()?;
//! let mut r = NpzReader::new(std::io::Cursor::new(bytes))?;
//! let a = r.read::<i32>("counts")?;
//! assert_eq!((a.shape.as_slice(), a.data[5]), (&[2usize, 3][..], 6));
//! # Ok::<(), fnav_tasks::Error>(())
//! ```

use std::fs::File;
use std::io::{BufReader, Read, Seek, Write};
use std::path::{Path, PathBuf};

use zip::ZipArchive;

use crate::error::{Error, Result};

/// The NPY magic string.
pub const MAGIC: &[u8; 6] = b"\x93NUMPY";

/// Data of every array starts at a multiple of this many bytes (the NPY spec's alignment).
pub const ALIGN: usize = 64;

/// A fixed-size little-endian element type with its NPY `descr`.
pub trait Element: Copy + Default + Send + Sync + 'static {
    /// numpy's dtype string (`'|u1'`, `'<i4'`, `'<f4'`, ...).
    const DESCR: &'static str;
    /// Bytes per element.
    const SIZE: usize;
    /// Appends the little-endian bytes of `self`.
    fn put(self, out: &mut Vec<u8>);
    /// Reads one element from exactly [`Element::SIZE`] little-endian bytes.
    fn get(bytes: &[u8]) -> Self;
}

macro_rules! element {
    ($t:ty, $descr:literal) => {
        impl Element for $t {
            const DESCR: &'static str = $descr;
            const SIZE: usize = std::mem::size_of::<$t>();
            #[inline]
            fn put(self, out: &mut Vec<u8>) {
                out.extend_from_slice(&self.to_le_bytes());
            }
            #[inline]
            fn get(bytes: &[u8]) -> Self {
                <$t>::from_le_bytes(bytes.try_into().expect("element width"))
            }
        }
    };
}

element!(u8, "|u1");
element!(i8, "|i1");
element!(u16, "<u2");
element!(i16, "<i2");
element!(u32, "<u4");
element!(i32, "<i4");
element!(u64, "<u8");
element!(i64, "<i8");
element!(f32, "<f4");
element!(f64, "<f8");

/// Whether two descrs name the same dtype (`'<u1'`, `'|u1'` and `'=u1'` are one byte each way).
fn same_descr(a: &str, b: &str) -> bool {
    let norm = |s: &str| -> String {
        let (order, rest) = s.split_at(1.min(s.len()));
        let one_byte = rest.ends_with('1');
        match order {
            "|" | "<" | "=" if one_byte => format!("|{rest}"),
            "=" => format!("<{rest}"),
            _ => s.to_string(),
        }
    };
    norm(a) == norm(b)
}

/// The NPY 1.0 preamble and header for an array of `descr` with `shape`, padded so that the
/// data that follows starts at a multiple of [`ALIGN`] bytes.
pub fn npy_header(descr: &str, shape: &[usize]) -> Vec<u8> {
    let shape_str = match shape {
        [] => "()".to_string(),
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|n| n.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let mut dict =
        format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape_str}, }}");
    // Preamble: magic (6) + version (2) + header length (2).
    let unpadded = 10 + dict.len() + 1;
    let total = unpadded.div_ceil(ALIGN) * ALIGN;
    dict.extend(std::iter::repeat_n(' ', total - unpadded));
    dict.push('\n');
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&[1, 0]);
    out.extend_from_slice(&(dict.len() as u16).to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    out
}

/// Writes one `.npy` file: header, then `data` (C order, `shape`'s product elements).
pub fn write_npy<T: Element>(w: &mut impl Write, shape: &[usize], data: &[T]) -> Result<()> {
    let n: usize = shape.iter().product();
    if n != data.len() {
        return Err(Error::Format(format!(
            "array of shape {shape:?} needs {n} elements, got {}",
            data.len()
        )));
    }
    let io = |e| Error::io("<npy stream>", e);
    w.write_all(&npy_header(T::DESCR, shape)).map_err(io)?;
    let mut buf = Vec::with_capacity(64 * 1024);
    for chunk in data.chunks((64 * 1024 / T::SIZE).max(1)) {
        buf.clear();
        for &x in chunk {
            x.put(&mut buf);
        }
        w.write_all(&buf).map_err(io)?;
    }
    Ok(())
}

/// A parsed NPY header.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NpyHeader {
    /// The dtype string as written.
    pub descr: String,
    /// The shape.
    pub shape: Vec<usize>,
}

/// Reads and parses an NPY preamble and header (versions 1.0 and 2.0, C order only).
pub fn read_npy_header(r: &mut impl Read) -> Result<NpyHeader> {
    let bad = |m: &str| Error::Format(format!("npy header: {m}"));
    let mut pre = [0u8; 8];
    r.read_exact(&mut pre)
        .map_err(|_| bad("shorter than the preamble"))?;
    if &pre[..6] != MAGIC {
        return Err(bad("no \\x93NUMPY magic"));
    }
    let len = match pre[6] {
        1 => {
            let mut b = [0u8; 2];
            r.read_exact(&mut b).map_err(|_| bad("truncated length"))?;
            u16::from_le_bytes(b) as usize
        }
        2 | 3 => {
            let mut b = [0u8; 4];
            r.read_exact(&mut b).map_err(|_| bad("truncated length"))?;
            u32::from_le_bytes(b) as usize
        }
        v => return Err(bad(&format!("unsupported version {v}"))),
    };
    let mut text = vec![0u8; len];
    r.read_exact(&mut text).map_err(|_| bad("truncated dict"))?;
    let text = String::from_utf8(text).map_err(|_| bad("dict is not text"))?;
    let field = |key: &str| -> Result<&str> {
        let k = format!("'{key}':");
        let at = text
            .find(&k)
            .ok_or_else(|| bad(&format!("no {key} in {text:?}")))?;
        Ok(text[at + k.len()..].trim_start())
    };
    let descr = field("descr")?;
    let descr = descr
        .strip_prefix('\'')
        .and_then(|s| s.split('\'').next())
        .ok_or_else(|| bad("descr is not a string"))?
        .to_string();
    if !field("fortran_order")?.starts_with("False") {
        return Err(bad("Fortran order is not supported"));
    }
    let shape = field("shape")?;
    let inner = shape
        .strip_prefix('(')
        .and_then(|s| s.split(')').next())
        .ok_or_else(|| bad("shape is not a tuple"))?;
    let shape = inner
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<usize>().map_err(|_| bad("shape entry")))
        .collect::<Result<Vec<_>>>()?;
    Ok(NpyHeader { descr, shape })
}

/// An n-dimensional array in C order.
#[derive(Clone, Debug, PartialEq)]
pub struct Array<T> {
    /// The shape.
    pub shape: Vec<usize>,
    /// The elements, C order.
    pub data: Vec<T>,
}

impl<T: Element> Array<T> {
    /// Elements per entry of the first axis (the product of the other axes).
    pub fn row_len(&self) -> usize {
        self.shape.iter().skip(1).product()
    }

    /// Entry `i` of the first axis, flattened.
    pub fn row(&self, i: usize) -> &[T] {
        let n = self.row_len();
        &self.data[i * n..(i + 1) * n]
    }
}

/// Reads one `.npy` stream whose dtype must be `T`'s.
pub fn read_npy<T: Element>(r: &mut impl Read) -> Result<Array<T>> {
    let h = read_npy_header(r)?;
    if !same_descr(&h.descr, T::DESCR) {
        return Err(Error::Format(format!(
            "npy dtype {} where {} was expected",
            h.descr,
            T::DESCR
        )));
    }
    let n: usize = h.shape.iter().product();
    let mut bytes = Vec::with_capacity(n * T::SIZE);
    // Reading to the end lets a zip member check its CRC and length.
    r.read_to_end(&mut bytes)
        .map_err(|e| Error::Format(format!("npy data unreadable: {e}")))?;
    if bytes.len() != n * T::SIZE {
        return Err(Error::Format(format!(
            "npy data of {} bytes does not fit shape {:?}",
            bytes.len(),
            h.shape
        )));
    }
    let data = if T::SIZE == 1 {
        bytes
            .iter()
            .map(|b| T::get(std::slice::from_ref(b)))
            .collect()
    } else {
        bytes.chunks_exact(T::SIZE).map(T::get).collect()
    };
    Ok(Array {
        shape: h.shape,
        data,
    })
}

/// How `.npz` members are stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Compression {
    /// No compression (`np.savez`).
    Stored,
    /// Deflate at a level in 0..=9 (`np.savez_compressed` uses 6).
    Deflate(u32),
}

/// A piece of an `.npz` member's data, compressed on its own (raw deflate ended by a sync
/// flush, so pieces concatenate into one valid deflate stream), with its CRC-32 and length.
/// Workers compress pieces in parallel; the writer only concatenates them.
#[derive(Clone, Debug)]
pub struct Piece {
    bytes: Vec<u8>,
    crc: crc32fast::Hasher,
    raw_len: u64,
}

impl Piece {
    /// Compresses `raw` (already little-endian bytes) as `compression` says.
    pub fn new(raw: &[u8], compression: Compression) -> Piece {
        let mut crc = crc32fast::Hasher::new();
        crc.update(raw);
        let bytes = match compression {
            Compression::Stored => raw.to_vec(),
            Compression::Deflate(level) => deflate_sync(raw, level),
        };
        Piece {
            bytes,
            crc,
            raw_len: raw.len() as u64,
        }
    }

    /// A piece of elements (converted to little-endian bytes first).
    pub fn of<T: Element>(data: &[T], compression: Compression) -> Piece {
        let mut raw = Vec::with_capacity(data.len() * T::SIZE);
        for &x in data {
            x.put(&mut raw);
        }
        Piece::new(&raw, compression)
    }

    /// Uncompressed bytes.
    pub fn raw_len(&self) -> u64 {
        self.raw_len
    }

    /// Compressed bytes held.
    pub fn len(&self) -> usize {
        self.bytes.len()
    }

    /// Whether it holds no bytes.
    pub fn is_empty(&self) -> bool {
        self.bytes.is_empty()
    }
}

/// Raw deflate of `raw` ended by a sync flush (byte-aligned, not final).
///
/// One call with room for the worst case: miniz_oxide skips the sync flush in a call that
/// only drains output left pending by the previous one, so a loop of calls on a small buffer
/// (flate2's `Write::flush` included) can end with the last block missing. With enough room
/// nothing is ever left pending.
fn deflate_sync(raw: &[u8], level: u32) -> Vec<u8> {
    use flate2::{Compress, FlushCompress};
    let mut c = Compress::new(flate2::Compression::new(level.min(9)), false);
    // Stored blocks bound deflate's expansion: 5 bytes per 16 KiB, plus the compressor's
    // internal output buffer and the flush marker.
    let mut out = Vec::with_capacity(raw.len() + raw.len() / 1024 + (256 << 10));
    c.compress_vec(raw, &mut out, FlushCompress::Sync)
        .expect("deflate into memory cannot fail");
    assert!(
        c.total_in() as usize == raw.len() && out.len() < out.capacity(),
        "deflate output buffer was too small"
    );
    out.shrink_to_fit();
    out
}

/// The final empty deflate block that ends a stream of sync-flushed pieces.
fn deflate_end() -> Vec<u8> {
    use flate2::{Compress, FlushCompress};
    let mut c = Compress::new(flate2::Compression::new(1), false);
    let mut out = Vec::with_capacity(64);
    c.compress_vec(&[], &mut out, FlushCompress::Finish)
        .expect("finishing an empty deflate stream cannot fail");
    out
}

/// Writes arrays into an `.npz` archive (a zip file: local headers, data, central directory),
/// from whole arrays ([`NpzWriter::add`]) or from pieces compressed elsewhere
/// ([`NpzWriter::add_pieces`]). Entries carry a fixed timestamp (1980-01-01), so the same
/// arrays always give the same bytes. Members and the archive must stay under 4 GiB (no
/// zip64); larger ones are refused.
pub struct NpzWriter<W: Write> {
    w: W,
    compression: Compression,
    offset: u64,
    central: Vec<u8>,
    entries: u16,
}

/// DOS date of 1980-01-01 (the zip epoch), time 00:00.
const DOS_DATE: u16 = (1 << 5) | 1;

impl<W: Write> NpzWriter<W> {
    /// A writer into `w` (a buffered file, a vector).
    pub fn new(w: W, compression: Compression) -> NpzWriter<W> {
        NpzWriter {
            w,
            compression,
            offset: 0,
            central: Vec::new(),
            entries: 0,
        }
    }

    /// The compression new pieces should use to match this archive.
    pub fn compression(&self) -> Compression {
        self.compression
    }

    /// Adds array `name` (stored as `name.npy`) of `shape` from C-order `data`.
    pub fn add<T: Element>(&mut self, name: &str, shape: &[usize], data: &[T]) -> Result<()> {
        let piece = Piece::of(data, self.compression);
        self.add_pieces::<T>(name, shape, &[&piece])
    }

    /// Adds array `name` of `shape` whose C-order data is the concatenation of `pieces`
    /// (made with this writer's [`NpzWriter::compression`]).
    pub fn add_pieces<T: Element>(
        &mut self,
        name: &str,
        shape: &[usize],
        pieces: &[&Piece],
    ) -> Result<()> {
        let n: usize = shape.iter().product();
        let have: u64 = pieces.iter().map(|p| p.raw_len).sum();
        if (n * T::SIZE) as u64 != have {
            return Err(Error::Format(format!(
                "array {name} of shape {shape:?} needs {} bytes, got {have}",
                n * T::SIZE
            )));
        }
        let header = Piece::new(&npy_header(T::DESCR, shape), self.compression);
        let end = match self.compression {
            Compression::Stored => Vec::new(),
            Compression::Deflate(_) => deflate_end(),
        };
        let mut crc = header.crc.clone();
        for p in pieces {
            crc.combine(&p.crc);
        }
        let crc = crc.finalize();
        let raw = header.raw_len + have;
        let packed = header.bytes.len() as u64
            + pieces.iter().map(|p| p.bytes.len() as u64).sum::<u64>()
            + end.len() as u64;
        let fname = format!("{name}.npy");
        let local = 30 + fname.len() as u64;
        if raw >= u32::MAX as u64 || self.offset + local + packed >= u32::MAX as u64 {
            return Err(Error::Format(format!(
                "array {name} would pass the 4 GiB zip limit; write smaller shards"
            )));
        }
        let method: u16 = match self.compression {
            Compression::Stored => 0,
            Compression::Deflate(_) => 8,
        };
        let mut h = Vec::with_capacity(local as usize);
        h.extend_from_slice(&0x0403_4b50u32.to_le_bytes());
        h.extend_from_slice(&20u16.to_le_bytes()); // version needed: 2.0
        h.extend_from_slice(&0u16.to_le_bytes()); // flags
        h.extend_from_slice(&method.to_le_bytes());
        h.extend_from_slice(&0u16.to_le_bytes()); // time
        h.extend_from_slice(&DOS_DATE.to_le_bytes());
        h.extend_from_slice(&crc.to_le_bytes());
        h.extend_from_slice(&(packed as u32).to_le_bytes());
        h.extend_from_slice(&(raw as u32).to_le_bytes());
        h.extend_from_slice(&(fname.len() as u16).to_le_bytes());
        h.extend_from_slice(&0u16.to_le_bytes()); // extra
        h.extend_from_slice(fname.as_bytes());
        let io = |e| Error::io(format!("<npz member {name}>"), e);
        self.w.write_all(&h).map_err(io)?;
        self.w.write_all(&header.bytes).map_err(io)?;
        for p in pieces {
            self.w.write_all(&p.bytes).map_err(io)?;
        }
        self.w.write_all(&end).map_err(io)?;

        let c = &mut self.central;
        c.extend_from_slice(&0x0201_4b50u32.to_le_bytes());
        c.extend_from_slice(&((3u16 << 8) | 20).to_le_bytes()); // made by: unix, 2.0
        c.extend_from_slice(&20u16.to_le_bytes());
        c.extend_from_slice(&0u16.to_le_bytes());
        c.extend_from_slice(&method.to_le_bytes());
        c.extend_from_slice(&0u16.to_le_bytes());
        c.extend_from_slice(&DOS_DATE.to_le_bytes());
        c.extend_from_slice(&crc.to_le_bytes());
        c.extend_from_slice(&(packed as u32).to_le_bytes());
        c.extend_from_slice(&(raw as u32).to_le_bytes());
        c.extend_from_slice(&(fname.len() as u16).to_le_bytes());
        c.extend_from_slice(&0u16.to_le_bytes()); // extra
        c.extend_from_slice(&0u16.to_le_bytes()); // comment
        c.extend_from_slice(&0u16.to_le_bytes()); // disk
        c.extend_from_slice(&0u16.to_le_bytes()); // internal attributes
        c.extend_from_slice(&((0o100644u32) << 16).to_le_bytes()); // regular file, rw-r--r--
        c.extend_from_slice(&(self.offset as u32).to_le_bytes());
        c.extend_from_slice(fname.as_bytes());
        self.offset += local + packed;
        self.entries = self
            .entries
            .checked_add(1)
            .ok_or_else(|| Error::Format("more than 65535 arrays in one npz".into()))?;
        Ok(())
    }

    /// Writes the central directory and returns the inner writer.
    pub fn finish(mut self) -> Result<W> {
        let io = |e| Error::io("<npz central directory>", e);
        if self.offset + self.central.len() as u64 >= u32::MAX as u64 {
            return Err(Error::Format("npz would pass the 4 GiB zip limit".into()));
        }
        let mut e = Vec::with_capacity(22);
        e.extend_from_slice(&0x0605_4b50u32.to_le_bytes());
        e.extend_from_slice(&0u16.to_le_bytes());
        e.extend_from_slice(&0u16.to_le_bytes());
        e.extend_from_slice(&self.entries.to_le_bytes());
        e.extend_from_slice(&self.entries.to_le_bytes());
        e.extend_from_slice(&(self.central.len() as u32).to_le_bytes());
        e.extend_from_slice(&(self.offset as u32).to_le_bytes());
        e.extend_from_slice(&0u16.to_le_bytes());
        self.w.write_all(&self.central).map_err(io)?;
        self.w.write_all(&e).map_err(io)?;
        self.w.flush().map_err(io)?;
        Ok(self.w)
    }
}

/// Reads arrays from an `.npz` archive.
pub struct NpzReader<R: Read + Seek> {
    archive: ZipArchive<R>,
    path: PathBuf,
}

impl NpzReader<BufReader<File>> {
    /// Opens an `.npz` file.
    pub fn open(path: &Path) -> Result<NpzReader<BufReader<File>>> {
        let f = File::open(path).map_err(|e| Error::io(path, e))?;
        let archive = ZipArchive::new(BufReader::new(f)).map_err(|e| Error::zip(path, e))?;
        Ok(NpzReader {
            archive,
            path: path.to_path_buf(),
        })
    }
}

impl<R: Read + Seek> NpzReader<R> {
    /// A reader over any seekable source.
    pub fn new(r: R) -> Result<NpzReader<R>> {
        let archive = ZipArchive::new(r).map_err(|e| Error::zip("<npz>", e))?;
        Ok(NpzReader {
            archive,
            path: PathBuf::from("<npz>"),
        })
    }

    /// Array names in archive order (without `.npy`).
    pub fn names(&self) -> Vec<String> {
        self.archive
            .file_names()
            .map(|n| n.strip_suffix(".npy").unwrap_or(n).to_string())
            .collect::<Vec<_>>()
    }

    fn entry(&mut self, name: &str) -> Result<zip::read::ZipFile<'_, R>> {
        let path = self.path.clone();
        self.archive
            .by_name(&format!("{name}.npy"))
            .map_err(|e| match e {
                zip::result::ZipError::FileNotFound => {
                    Error::Format(format!("{}: no array {name:?}", path.display()))
                }
                e => Error::zip(path, e),
            })
    }

    /// The header (dtype and shape) of array `name`, without reading its data.
    pub fn header(&mut self, name: &str) -> Result<NpyHeader> {
        let mut f = self.entry(name)?;
        read_npy_header(&mut f)
    }

    /// Reads array `name`, whose dtype must be `T`'s.
    pub fn read<T: Element>(&mut self, name: &str) -> Result<Array<T>> {
        let path = self.path.clone();
        let mut f = self.entry(name)?;
        read_npy(&mut f).map_err(|e| match e {
            Error::Format(m) => Error::Format(format!("{} [{name}]: {m}", path.display())),
            e => e,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    #[test]
    fn header_follows_the_npy_spec() {
        let h = npy_header("<i4", &[3, 40]);
        assert_eq!(&h[..6], MAGIC);
        assert_eq!(&h[6..8], &[1, 0]);
        let len = u16::from_le_bytes([h[8], h[9]]) as usize;
        assert_eq!(h.len(), 10 + len);
        assert_eq!(h.len() % ALIGN, 0);
        assert_eq!(*h.last().unwrap(), b'\n');
        let text = std::str::from_utf8(&h[10..]).unwrap();
        assert!(text.starts_with("{'descr': '<i4', 'fortran_order': False, 'shape': (3, 40), }"));
        assert!(text.trim_end_matches('\n').ends_with(' ') || text.ends_with("}\n"));
        assert!(npy_header("|u1", &[7]).windows(6).any(|w| w == b"(7,), "));
        assert!(npy_header("<f4", &[]).windows(4).any(|w| w == b"(), "));
        // A long shape still aligns.
        let long = npy_header("<u8", &[123456789, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12]);
        assert_eq!(long.len() % ALIGN, 0);
        let parsed = read_npy_header(&mut Cursor::new(&long)).unwrap();
        assert_eq!(parsed.descr, "<u8");
        assert_eq!(parsed.shape[0], 123456789);
    }

    #[test]
    fn big_pieces_roundtrip_at_every_level() {
        // Pseudo-random bytes of mixed entropy, several hundred KB (a sync flush that must
        // drain a full output buffer).
        let mut x = 12345u64;
        let raw: Vec<u8> = (0..700_001)
            .map(|i| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                if i % 3 == 0 { 0 } else { (x >> 56) as u8 }
            })
            .collect();
        for comp in [
            Compression::Stored,
            Compression::Deflate(1),
            Compression::Deflate(9),
        ] {
            let parts: Vec<Piece> = raw.chunks(100_003).map(|c| Piece::new(c, comp)).collect();
            let mut w = NpzWriter::new(Vec::new(), comp);
            w.add_pieces::<u8>("a", &[raw.len()], &parts.iter().collect::<Vec<_>>())
                .unwrap();
            w.add("b", &[raw.len()], &raw).unwrap();
            let mut r = NpzReader::new(Cursor::new(w.finish().unwrap())).unwrap();
            assert_eq!(r.read::<u8>("a").unwrap().data, raw, "{comp:?}");
            assert_eq!(r.read::<u8>("b").unwrap().data, raw, "{comp:?}");
        }
    }

    #[test]
    fn dtypes_are_numpys() {
        assert_eq!(u8::DESCR, "|u1");
        assert_eq!(i16::DESCR, "<i2");
        assert_eq!(u16::DESCR, "<u2");
        assert_eq!(i32::DESCR, "<i4");
        assert_eq!(i64::DESCR, "<i8");
        assert_eq!(u64::DESCR, "<u8");
        assert_eq!(f32::DESCR, "<f4");
        assert!(same_descr("<u1", "|u1") && same_descr("=i4", "<i4"));
        assert!(!same_descr("<u2", "<i2") && !same_descr(">i4", "<i4"));
    }

    #[test]
    fn npy_bytes_are_little_endian_c_order() {
        let mut buf = Vec::new();
        write_npy(&mut buf, &[2], &[1i16, -2]).unwrap();
        // numpy's own header for this array is 128 bytes too.
        assert_eq!(buf.len(), 128 + 4);
        assert_eq!(&buf[128..], &[1, 0, 0xFE, 0xFF]);
        assert!(write_npy(&mut Vec::new(), &[3], &[1i16, 2]).is_err());
    }

    #[test]
    fn npz_roundtrips_every_dtype_both_ways_and_is_reproducible() {
        for comp in [
            Compression::Stored,
            Compression::Deflate(1),
            Compression::Deflate(6),
        ] {
            let write = || {
                let mut w = NpzWriter::new(Vec::new(), comp);
                w.add("u8", &[2, 3], &[0u8, 1, 2, 3, 254, 255]).unwrap();
                w.add("i16", &[3], &[-1i16, 0, i16::MAX]).unwrap();
                w.add("i32", &[2, 2], &[i32::MIN, -5, 5, i32::MAX]).unwrap();
                w.add("i64", &[0], &[] as &[i64]).unwrap();
                w.add("u64", &[1], &[u64::MAX]).unwrap();
                w.add("f32", &[2], &[0.5f32, -1e-30]).unwrap();
                w.add("scalar", &[], &[7u16]).unwrap();
                // The same array from pieces.
                let pieces = [
                    Piece::new(&[9, 8], comp),
                    Piece::new(&[], comp),
                    Piece::new(&[7], comp),
                ];
                w.add_pieces::<u8>("pieces", &[3], &pieces.iter().collect::<Vec<_>>())
                    .unwrap();
                assert!(w.add_pieces::<u8>("bad", &[4], &[&pieces[0]]).is_err());
                w.finish().unwrap()
            };
            let bytes = write();
            assert_eq!(bytes, write(), "same arrays, same bytes");
            let mut r = NpzReader::new(Cursor::new(bytes)).unwrap();
            assert_eq!(
                r.names(),
                ["u8", "i16", "i32", "i64", "u64", "f32", "scalar", "pieces"]
            );
            assert_eq!(r.read::<u8>("pieces").unwrap().data, [9, 8, 7]);
            let a = r.read::<u8>("u8").unwrap();
            assert_eq!(a.shape, [2, 3]);
            assert_eq!(a.row(1), &[3, 254, 255]);
            assert_eq!(r.read::<i16>("i16").unwrap().data, [-1, 0, i16::MAX]);
            assert_eq!(
                r.read::<i32>("i32").unwrap().data,
                [i32::MIN, -5, 5, i32::MAX]
            );
            let e = r.read::<i64>("i64").unwrap();
            assert_eq!((e.shape, e.data.len()), (vec![0], 0));
            assert_eq!(r.read::<u64>("u64").unwrap().data, [u64::MAX]);
            assert_eq!(r.read::<f32>("f32").unwrap().data, [0.5, -1e-30]);
            let s = r.read::<u16>("scalar").unwrap();
            assert_eq!((s.shape.len(), s.data[0]), (0, 7));
            assert!(r.read::<i32>("u8").is_err(), "dtype is checked");
            assert!(r.read::<u8>("nope").is_err());
            assert_eq!(r.header("i32").unwrap().shape, [2, 2]);
        }
    }
}
