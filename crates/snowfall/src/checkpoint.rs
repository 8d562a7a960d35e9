//! An accumulation saved part-way, to be resumed: the live snow grid's parcel counts and
//! overhangs, column tops, the clearance stamps and the parcel accounts at a batch where the
//! pipeline is drained (every [`RESUMABLE_EVERY`] batches, in every run alike, so a run that
//! was resumed settles exactly the parcels an uninterrupted one does, in the same order).
//!
//! Promise: [`AccumulateCheckpoint::from_bytes`] of [`AccumulateCheckpoint::to_bytes`] is the
//! same checkpoint, and resuming from it gives the grid and report of the uninterrupted run,
//! bit for bit. Damaged or foreign bytes (wrong magic, version, lengths, checksum) are an
//! error, never a panic. The bytes hold no file I/O: the caller writes them (atomically).

use crate::error::SnowfallError;
use snowscape_core::rng::fnv1a;

/// Parcel batches (of 8192) between the points where an accumulation can be saved.
pub const RESUMABLE_EVERY: u64 = 16;

const MAGIC: &[u8; 8] = b"SNOWACC\0";
const VERSION: u32 = 1;

/// The state of an accumulation at the start of batch [`AccumulateCheckpoint::batch`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AccumulateCheckpoint {
    /// The batch the resumed run traces first (a multiple of [`RESUMABLE_EVERY`]).
    pub batch: u64,
    /// Parcels of the whole accumulation (a check that the settings are the same).
    pub n_parcels: u64,
    /// The grid's dims `[nx, ny, nz]` (a check).
    pub dims: [u64; 3],
    /// Parcels per voxel (a check).
    pub m: u8,
    /// Time-lapse snapshots already handed out.
    pub next_snapshot: u64,
    pub(crate) count: Vec<u8>,
    pub(crate) over: Vec<u8>,
    pub(crate) col_top: Vec<u16>,
    pub(crate) stamps: Vec<u32>,
    pub(crate) forced: u64,
    pub(crate) settled: u64,
    pub(crate) escaped: u64,
    pub(crate) escaped_bottom: u64,
    pub(crate) escaped_top: u64,
    pub(crate) retraced: u64,
}

impl AccumulateCheckpoint {
    /// Parcels settled or escaped so far.
    pub fn parcels_done(&self) -> u64 {
        self.settled.saturating_add(self.escaped)
    }

    /// The checkpoint as bytes: magic, version, the fields little-endian, the arrays with
    /// their lengths, and an FNV-1a checksum of everything before it.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut b = Vec::with_capacity(
            64 + self.count.len() * 2 + self.col_top.len() * 2 + self.stamps.len() * 4,
        );
        b.extend_from_slice(MAGIC);
        b.extend_from_slice(&VERSION.to_le_bytes());
        for v in [
            self.batch,
            self.n_parcels,
            self.dims[0],
            self.dims[1],
            self.dims[2],
            u64::from(self.m),
            self.next_snapshot,
            self.forced,
            self.settled,
            self.escaped,
            self.escaped_bottom,
            self.escaped_top,
            self.retraced,
        ] {
            b.extend_from_slice(&v.to_le_bytes());
        }
        b.extend_from_slice(&(self.count.len() as u64).to_le_bytes());
        b.extend_from_slice(&self.count);
        b.extend_from_slice(&(self.over.len() as u64).to_le_bytes());
        b.extend_from_slice(&self.over);
        b.extend_from_slice(&(self.col_top.len() as u64).to_le_bytes());
        b.extend(self.col_top.iter().flat_map(|v| v.to_le_bytes()));
        b.extend_from_slice(&(self.stamps.len() as u64).to_le_bytes());
        b.extend(self.stamps.iter().flat_map(|v| v.to_le_bytes()));
        let sum = fnv1a(&b);
        b.extend_from_slice(&sum.to_le_bytes());
        b
    }

    /// Reads [`AccumulateCheckpoint::to_bytes`]'s bytes back.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, SnowfallError> {
        let bad = |why: &str| SnowfallError::Checkpoint(why.to_string());
        if bytes.len() < MAGIC.len() + 4 + 8 || &bytes[..8] != MAGIC {
            return Err(bad("not an accumulation checkpoint (wrong magic)"));
        }
        let (body, sum) = bytes.split_at(bytes.len() - 8);
        if fnv1a(body).to_le_bytes() != sum {
            return Err(bad("checksum mismatch (the file is damaged or truncated)"));
        }
        let mut r = Reader { b: body, at: 8 };
        let version = u32::from_le_bytes(r.take::<4>().ok_or_else(|| bad("truncated"))?);
        if version != VERSION {
            return Err(bad(&format!(
                "format version {version}, this version reads {VERSION}"
            )));
        }
        let mut f = [0u64; 13];
        for v in &mut f {
            *v = r.u64().ok_or_else(|| bad("truncated header"))?;
        }
        let count = r.bytes().ok_or_else(|| bad("truncated counts"))?.to_vec();
        let over = r
            .bytes()
            .ok_or_else(|| bad("truncated overhangs"))?
            .to_vec();
        let col_top = r
            .array::<2>()
            .ok_or_else(|| bad("truncated column tops"))?
            .map(u16::from_le_bytes)
            .collect();
        let stamps = r
            .array::<4>()
            .ok_or_else(|| bad("truncated stamps"))?
            .map(u32::from_le_bytes)
            .collect();
        if r.at != body.len() {
            return Err(bad("trailing bytes"));
        }
        let m = u8::try_from(f[5]).map_err(|_| bad("parcels per voxel out of range"))?;
        Ok(Self {
            batch: f[0],
            n_parcels: f[1],
            dims: [f[2], f[3], f[4]],
            m,
            next_snapshot: f[6],
            forced: f[7],
            settled: f[8],
            escaped: f[9],
            escaped_bottom: f[10],
            escaped_top: f[11],
            retraced: f[12],
            count,
            over,
            col_top,
            stamps,
        })
    }
}

/// A cursor over checkpoint bytes; every read is bounds-checked.
struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take<const N: usize>(&mut self) -> Option<[u8; N]> {
        let s = self.b.get(self.at..self.at.checked_add(N)?)?;
        self.at += N;
        s.try_into().ok()
    }

    fn u64(&mut self) -> Option<u64> {
        self.take::<8>().map(u64::from_le_bytes)
    }

    fn bytes(&mut self) -> Option<&'a [u8]> {
        let n = usize::try_from(self.u64()?).ok()?;
        let s = self.b.get(self.at..self.at.checked_add(n)?)?;
        self.at += n;
        Some(s)
    }

    fn array<const N: usize>(&mut self) -> Option<impl Iterator<Item = [u8; N]> + 'a> {
        let n = usize::try_from(self.u64()?).ok()?;
        let len = n.checked_mul(N)?;
        let s = self.b.get(self.at..self.at.checked_add(len)?)?;
        self.at += len;
        Some(s.chunks_exact(N).map(|c| c.try_into().unwrap_or([0; N])))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> AccumulateCheckpoint {
        AccumulateCheckpoint {
            batch: 32,
            n_parcels: 300_000,
            dims: [3, 4, 5],
            m: 4,
            next_snapshot: 1,
            count: (0..60).map(|i| (i % 5) as u8).collect(),
            over: (0..60).map(|i| (i % 3) as u8).collect(),
            col_top: (0..15).collect(),
            stamps: vec![0, 7, 31],
            forced: 2,
            settled: 250_000,
            escaped: 12,
            escaped_bottom: 10,
            escaped_top: 2,
            retraced: 99,
        }
    }

    #[test]
    fn bytes_round_trip() {
        let c = sample();
        assert_eq!(AccumulateCheckpoint::from_bytes(&c.to_bytes()).unwrap(), c);
        assert_eq!(c.parcels_done(), 250_012);
    }

    #[test]
    fn damage_is_an_error() {
        let b = sample().to_bytes();
        for cut in [0, 7, 12, 40, b.len() / 2, b.len() - 1] {
            assert!(
                AccumulateCheckpoint::from_bytes(&b[..cut]).is_err(),
                "cut {cut}"
            );
        }
        let mut flipped = b.clone();
        flipped[100] ^= 1;
        let e = AccumulateCheckpoint::from_bytes(&flipped).unwrap_err();
        assert!(e.to_string().contains("checksum"), "{e}");
    }
}
