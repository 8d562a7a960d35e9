//! A melt saved between two steps, to be resumed: the cells' state, the views cached with
//! their normals, where the next surface can be, the accounts and the report so far.
//! Everything else a step keeps (what rays see, the blurred field, the conduction links, the
//! columns) is a function of the cells and is built again from them on resume.
//!
//! Promise: [`MeltCheckpoint::from_bytes`] of [`MeltCheckpoint::to_bytes`] is the same
//! checkpoint, and a melt resumed from it ends with the uninterrupted melt's state and report
//! (apart from its timings), bit for bit. Damaged or foreign bytes are an error, never a
//! panic. The bytes hold no file I/O: the caller writes them.

use crate::state::Cells;
use crate::surface::View;
use crate::{EnergyTerms, MeltError, MeltReport};
use glam::Vec3;
use snowscape_core::rng::fnv1a;

const MAGIC: &[u8; 8] = b"SNOWMLT\0";
const VERSION: u32 = 1;

/// The state of a melt before step [`MeltCheckpoint::step`].
#[derive(Clone, Debug)]
pub struct MeltCheckpoint {
    /// The step the resumed melt runs first.
    pub step: u64,
    /// Steps of the whole melt (a check that the settings are the same).
    pub steps: u64,
    /// Time-lapse frames handed out so far.
    pub frames: u64,
    pub(crate) cells: Cells,
    pub(crate) views: Vec<Option<(Vec3, View)>>,
    pub(crate) candidates: Option<Vec<u32>>,
    pub(crate) last_refresh: f64,
    pub(crate) emptied_since: u64,
    pub(crate) report: MeltReport,
    /// heat_before, melted, refrozen, drained, to_ground.
    pub(crate) accounts: [f64; 5],
}

/// Little-endian output.
struct Out(Vec<u8>);

impl Out {
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f32(&mut self, v: f32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        v.iter().for_each(|&x| self.f64(x));
    }
    fn u32s(&mut self, v: &[u32]) {
        self.u64(v.len() as u64);
        v.iter()
            .for_each(|&x| self.0.extend_from_slice(&x.to_le_bytes()));
    }
}

/// A bounds-checked cursor over checkpoint bytes.
struct In<'a> {
    b: &'a [u8],
    at: usize,
}

impl In<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], MeltError> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.b.len());
        let end = end.ok_or_else(|| bad("truncated"))?;
        let s = &self.b[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn u64(&mut self) -> Result<u64, MeltError> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().unwrap_or([0; 8]),
        ))
    }
    fn f64(&mut self) -> Result<f64, MeltError> {
        Ok(f64::from_bits(self.u64()?))
    }
    fn f32(&mut self) -> Result<f32, MeltError> {
        Ok(f32::from_le_bytes(
            self.take(4)?.try_into().unwrap_or([0; 4]),
        ))
    }
    fn len(&mut self, elem: usize) -> Result<usize, MeltError> {
        let n = usize::try_from(self.u64()?).map_err(|_| bad("length out of range"))?;
        if n.checked_mul(elem)
            .is_none_or(|b| b > self.b.len() - self.at)
        {
            return Err(bad("truncated array"));
        }
        Ok(n)
    }
    fn f64s(&mut self) -> Result<Vec<f64>, MeltError> {
        let n = self.len(8)?;
        (0..n).map(|_| self.f64()).collect()
    }
    fn u32s(&mut self) -> Result<Vec<u32>, MeltError> {
        let n = self.len(4)?;
        let s = self.take(n * 4)?;
        Ok(s.chunks_exact(4)
            .map(|c| u32::from_le_bytes(c.try_into().unwrap_or([0; 4])))
            .collect())
    }
}

fn bad(why: &str) -> MeltError {
    MeltError::Checkpoint(why.to_string())
}

/// The report's fields but its timings, in a fixed order.
fn report_fields(r: &MeltReport) -> [f64; 29] {
    let e = &r.energy;
    [
        r.hours,
        r.steps as f64,
        r.conduction_substeps as f64,
        r.energy_absorbed_j,
        e.direct_j,
        e.diffuse_j,
        e.reflected_j,
        e.longwave_sky_j,
        e.longwave_objects_j,
        e.longwave_warm_j,
        e.sensible_j,
        e.emitted_j,
        e.ground_j,
        e.prescribed_j,
        r.sensible_heat_change_j,
        r.latent_melt_j,
        r.latent_refreeze_j,
        r.passed_to_ground_j,
        r.ice_before_kg,
        r.ice_after_kg,
        r.meltwater_kg,
        r.refrozen_kg,
        r.drained_kg,
        r.water_held_kg,
        r.fallen_kg,
        r.surface_voxels as f64,
        r.snow_voxels as f64,
        r.snow_volume_before_m3,
        r.snow_volume_after_m3,
    ]
}

impl MeltCheckpoint {
    /// The checkpoint as bytes (magic, version, fields little-endian, FNV-1a checksum).
    pub fn to_bytes(&self) -> Vec<u8> {
        let c = &self.cells;
        let mut o = Out(Vec::with_capacity(
            64 + c.len() * 45 + self.views.len() * 32,
        ));
        o.0.extend_from_slice(MAGIC);
        o.0.extend_from_slice(&VERSION.to_le_bytes());
        for v in [self.step, self.steps, self.frames, self.emptied_since] {
            o.u64(v);
        }
        for v in [c.dims.nx, c.dims.ny, c.dims.nz] {
            o.u64(v as u64);
        }
        o.f64(c.h);
        o.f64(self.last_refresh);
        self.accounts.iter().for_each(|&a| o.f64(a));
        let r = &self.report;
        for v in [
            r.surface_seconds,
            r.view_seconds,
            r.energy_seconds,
            r.conduction_seconds,
            r.water_seconds,
        ] {
            o.f64(v);
        }
        for v in report_fields(r) {
            o.f64(v);
        }
        o.u32s(&c.voxel);
        for v in [&c.ice, &c.fill, &c.heat, &c.water, &c.grain] {
            o.f64s(v);
        }
        o.u64(c.wet.len() as u64);
        o.0.extend(c.wet.iter().map(|&w| u8::from(w)));
        o.u64(self.views.len() as u64);
        for v in &self.views {
            match v {
                None => o.0.push(0),
                Some((n, view)) => {
                    o.0.push(1);
                    n.to_array().iter().for_each(|&x| o.f32(x));
                    o.f32(view.sky);
                    o.f32(view.snow);
                    o.f32(view.solid_eps);
                    o.u64(view.warm.len() as u64);
                    view.warm.iter().for_each(|&x| o.f32(x));
                }
            }
        }
        match &self.candidates {
            None => o.0.push(0),
            Some(c) => {
                o.0.push(1);
                o.u32s(c);
            }
        }
        let sum = fnv1a(&o.0);
        o.u64(sum);
        o.0
    }

    /// Reads [`MeltCheckpoint::to_bytes`]'s bytes back.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, MeltError> {
        if bytes.len() < 20 || &bytes[..8] != MAGIC {
            return Err(bad("not a melt checkpoint (wrong magic)"));
        }
        let (body, sum) = bytes.split_at(bytes.len() - 8);
        if fnv1a(body).to_le_bytes() != sum {
            return Err(bad("checksum mismatch (the file is damaged or truncated)"));
        }
        let mut r = In { b: body, at: 8 };
        let version = u32::from_le_bytes(r.take(4)?.try_into().unwrap_or([0; 4]));
        if version != VERSION {
            return Err(bad(&format!(
                "format version {version}, this version reads {VERSION}"
            )));
        }
        let (step, steps, frames, emptied_since) = (r.u64()?, r.u64()?, r.u64()?, r.u64()?);
        let mut d = [0usize; 3];
        for v in &mut d {
            *v = usize::try_from(r.u64()?).map_err(|_| bad("dims out of range"))?;
        }
        let dims = snowscape_core::Dims::new(d[0], d[1], d[2]);
        let h = r.f64()?;
        let last_refresh = r.f64()?;
        let mut accounts = [0.0; 5];
        for a in &mut accounts {
            *a = r.f64()?;
        }
        let mut t = [0.0; 5];
        for v in &mut t {
            *v = r.f64()?;
        }
        let mut f = [0.0; 29];
        for v in &mut f {
            *v = r.f64()?;
        }
        let report = MeltReport {
            hours: f[0],
            steps: f[1] as u64,
            conduction_substeps: f[2] as u64,
            energy_absorbed_j: f[3],
            energy: EnergyTerms {
                direct_j: f[4],
                diffuse_j: f[5],
                reflected_j: f[6],
                longwave_sky_j: f[7],
                longwave_objects_j: f[8],
                longwave_warm_j: f[9],
                sensible_j: f[10],
                emitted_j: f[11],
                ground_j: f[12],
                prescribed_j: f[13],
            },
            sensible_heat_change_j: f[14],
            latent_melt_j: f[15],
            latent_refreeze_j: f[16],
            passed_to_ground_j: f[17],
            ice_before_kg: f[18],
            ice_after_kg: f[19],
            meltwater_kg: f[20],
            refrozen_kg: f[21],
            drained_kg: f[22],
            water_held_kg: f[23],
            fallen_kg: f[24],
            surface_voxels: f[25] as u64,
            snow_voxels: f[26] as u64,
            snow_volume_before_m3: f[27],
            snow_volume_after_m3: f[28],
            seconds: 0.0,
            surface_seconds: t[0],
            view_seconds: t[1],
            energy_seconds: t[2],
            conduction_seconds: t[3],
            water_seconds: t[4],
        };
        let voxel = r.u32s()?;
        let n = voxel.len();
        let mut arrays = Vec::with_capacity(5);
        for _ in 0..5 {
            let a = r.f64s()?;
            if a.len() != n {
                return Err(bad("cell arrays of different lengths"));
            }
            arrays.push(a);
        }
        let wn = r.len(1)?;
        if wn != n {
            return Err(bad("cell arrays of different lengths"));
        }
        let wet = r.take(wn)?.iter().map(|&b| b != 0).collect();
        // The voxel → cell index is built by the melt that resumes, once it has checked the
        // grid against its own (nothing here is allocated by a size the file claims).
        let index = Vec::new();
        let grain = arrays.pop().unwrap_or_default();
        let water = arrays.pop().unwrap_or_default();
        let heat = arrays.pop().unwrap_or_default();
        let fill = arrays.pop().unwrap_or_default();
        let ice = arrays.pop().unwrap_or_default();
        let cells = Cells {
            dims,
            h,
            index,
            voxel,
            ice,
            fill,
            heat,
            water,
            grain,
            wet,
        };
        let nv = r.len(1)?;
        let mut views = Vec::with_capacity(nv);
        for _ in 0..nv {
            match r.take(1)?[0] {
                0 => views.push(None),
                1 => {
                    let nrm = Vec3::new(r.f32()?, r.f32()?, r.f32()?);
                    let (sky, snow, solid_eps) = (r.f32()?, r.f32()?, r.f32()?);
                    let k = r.len(4)?;
                    let warm = (0..k).map(|_| r.f32()).collect::<Result<_, _>>()?;
                    views.push(Some((
                        nrm,
                        View {
                            sky,
                            snow,
                            solid_eps,
                            warm,
                        },
                    )));
                }
                _ => return Err(bad("bad view tag")),
            }
        }
        let candidates = match r.take(1)?[0] {
            0 => None,
            1 => Some(r.u32s()?),
            _ => return Err(bad("bad candidates tag")),
        };
        if r.at != body.len() {
            return Err(bad("trailing bytes"));
        }
        Ok(Self {
            step,
            steps,
            frames,
            cells,
            views,
            candidates,
            last_refresh,
            emptied_since,
            report,
            accounts,
        })
    }
}
