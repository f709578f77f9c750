//! Frames of a run for ParaView and OVITO: VTK XML PolyData (`frames/frame-NNNNN.vtp`), one
//! per frame, and a `run.pvd` collection with the physical times.
//!
//! Points are the particles at their deformed positions, with the displacement, velocity and
//! rotation as point data; lines are the intact bonds with Ψ/Ψ0 as cell data, followed by the
//! bonds that broke since the previous frame (`broken` = 1, `break_time_s` set; −1 on intact
//! bonds). Arrays are binary (base64 of a UInt32 byte count and the little-endian values), in
//! single precision where they are for looking at (positions, fields) and double for break
//! times, so a frame of the 200 × 152 strip is about 3.6 MB. The XML is written with quick-xml.

use crate::atomic::with_temp;
use crate::ReportError;
use base64::Engine;
use brittle_core::bond::{bond_psi, bond_strains};
use brittle_core::history::{Frame, FrameSink};
use brittle_core::{Lattice, Material};
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, BytesText, Event};
use quick_xml::Writer;
use std::io::Write;
use std::path::{Path, PathBuf};

/// One array of a frame.
enum Values<'a> {
    /// Stored as Float32: positions, displacements and Ψ/Ψ0 are for looking at, and halve the file.
    F32(&'a [f64]),
    F64(&'a [f64]),
    I32(&'a [i64]),
    U8(&'a [u8]),
}

fn encode(v: &Values) -> String {
    let mut raw: Vec<u8> = Vec::new();
    match v {
        Values::F32(x) => x.iter().for_each(|&a| raw.extend_from_slice(&(a as f32).to_le_bytes())),
        Values::F64(x) => x.iter().for_each(|a| raw.extend_from_slice(&a.to_le_bytes())),
        Values::I32(x) => x.iter().for_each(|&a| raw.extend_from_slice(&(a as i32).to_le_bytes())),
        Values::U8(x) => raw.extend_from_slice(x),
    }
    let mut block = (raw.len() as u32).to_le_bytes().to_vec();
    block.extend_from_slice(&raw);
    base64::engine::general_purpose::STANDARD.encode(block)
}

fn data_array<W: Write>(w: &mut Writer<W>, name: &str, comps: usize, v: Values) -> std::io::Result<()> {
    let ty = match v {
        Values::F32(_) => "Float32",
        Values::F64(_) => "Float64",
        Values::I32(_) => "Int32",
        Values::U8(_) => "UInt8",
    };
    let comps = comps.to_string();
    let mut e = BytesStart::new("DataArray");
    e.extend_attributes([("type", ty), ("Name", name), ("NumberOfComponents", comps.as_str()), ("format", "binary")]);
    w.write_event(Event::Start(e))?;
    w.write_event(Event::Text(BytesText::new(&encode(&v))))?;
    w.write_event(Event::End(BytesEnd::new("DataArray")))
}

fn open<W: Write>(w: &mut Writer<W>, name: &str, attrs: &[(&str, &str)]) -> std::io::Result<()> {
    let mut e = BytesStart::new(name);
    e.extend_attributes(attrs.iter().copied());
    w.write_event(Event::Start(e))
}

fn close<W: Write>(w: &mut Writer<W>, name: &str) -> std::io::Result<()> {
    w.write_event(Event::End(BytesEnd::new(name)))
}

/// The arrays of one frame, gathered from the state.
pub struct FrameData {
    /// Deformed positions, 3 per point.
    pub points: Vec<f64>,
    /// Displacement, 3 per point.
    pub displacement: Vec<f64>,
    /// Velocity, 3 per point.
    pub velocity: Vec<f64>,
    /// Rotation φ, rad.
    pub rotation: Vec<f64>,
    /// Line end points, 2 per line.
    pub connectivity: Vec<i64>,
    /// Ψ/Ψ0 per line (0 on broken lines).
    pub psi_over_psi0: Vec<f64>,
    /// 1 on lines of bonds broken since the previous frame.
    pub broken: Vec<u8>,
    /// Break time per line, s (−1 on intact bonds).
    pub break_time_s: Vec<f64>,
}

/// Gather a frame's arrays.
pub fn frame_data(f: &Frame, lat: &Lattice, m: &Material) -> FrameData {
    let s = f.system;
    let n = s.particles();
    let mut d = FrameData {
        points: Vec::with_capacity(3 * n),
        displacement: Vec::with_capacity(3 * n),
        velocity: Vec::with_capacity(3 * n),
        rotation: s.phi.clone(),
        connectivity: Vec::new(),
        psi_over_psi0: Vec::new(),
        broken: Vec::new(),
        break_time_s: Vec::new(),
    };
    for p in 0..n {
        d.points.extend_from_slice(&[lat.x[p] + s.ux[p], lat.y[p] + s.uy[p], 0.0]);
        d.displacement.extend_from_slice(&[s.ux[p], s.uy[p], 0.0]);
        d.velocity.extend_from_slice(&[s.vx[p], s.vy[p], 0.0]);
    }
    let (e, g) = (m.e_pa, m.g_pa());
    for k in s.intact() {
        let (i, j) = s.ends(k);
        let st = bond_strains(&s.frame(k), &s.dof(i), &s.dof(j));
        d.connectivity.extend_from_slice(&[i as i64, j as i64]);
        d.psi_over_psi0.push(bond_psi(e, s.psi_shear_modulus(k, e, g), lat.bh[s.bid[k] as usize], &st) / f.psi0);
        d.broken.push(0);
        d.break_time_s.push(-1.0);
    }
    for &(b, t) in f.broken_since {
        d.connectivity.extend_from_slice(&[lat.bi[b as usize] as i64, lat.bj[b as usize] as i64]);
        d.psi_over_psi0.push(0.0);
        d.broken.push(1);
        d.break_time_s.push(t);
    }
    d
}

/// Write one frame as VTK XML PolyData.
pub fn write_vtp(path: &Path, d: &FrameData) -> Result<(), ReportError> {
    with_temp(path, |file| {
        let mut w = Writer::new(std::io::BufWriter::new(file));
        let io = |e: std::io::Error| e.to_string();
        let (np, nl) = ((d.points.len() / 3).to_string(), (d.connectivity.len() / 2).to_string());
        w.write_event(Event::Decl(BytesDecl::new("1.0", None, None))).map_err(io)?;
        open(&mut w, "VTKFile", &[("type", "PolyData"), ("version", "0.1"), ("byte_order", "LittleEndian"), ("header_type", "UInt32")]).map_err(io)?;
        open(&mut w, "PolyData", &[]).map_err(io)?;
        open(&mut w, "Piece", &[("NumberOfPoints", &np), ("NumberOfVerts", "0"), ("NumberOfLines", &nl), ("NumberOfStrips", "0"), ("NumberOfPolys", "0")]).map_err(io)?;
        open(&mut w, "PointData", &[("Vectors", "displacement"), ("Scalars", "rotation")]).map_err(io)?;
        data_array(&mut w, "displacement", 3, Values::F32(&d.displacement)).map_err(io)?;
        data_array(&mut w, "velocity", 3, Values::F32(&d.velocity)).map_err(io)?;
        data_array(&mut w, "rotation", 1, Values::F32(&d.rotation)).map_err(io)?;
        close(&mut w, "PointData").map_err(io)?;
        open(&mut w, "CellData", &[("Scalars", "psi_over_psi0")]).map_err(io)?;
        data_array(&mut w, "psi_over_psi0", 1, Values::F32(&d.psi_over_psi0)).map_err(io)?;
        data_array(&mut w, "broken", 1, Values::U8(&d.broken)).map_err(io)?;
        data_array(&mut w, "break_time_s", 1, Values::F64(&d.break_time_s)).map_err(io)?;
        close(&mut w, "CellData").map_err(io)?;
        open(&mut w, "Points", &[]).map_err(io)?;
        data_array(&mut w, "Points", 3, Values::F32(&d.points)).map_err(io)?;
        close(&mut w, "Points").map_err(io)?;
        open(&mut w, "Lines", &[]).map_err(io)?;
        data_array(&mut w, "connectivity", 1, Values::I32(&d.connectivity)).map_err(io)?;
        let offsets: Vec<i64> = (1..=d.connectivity.len() as i64 / 2).map(|k| 2 * k).collect();
        data_array(&mut w, "offsets", 1, Values::I32(&offsets)).map_err(io)?;
        close(&mut w, "Lines").map_err(io)?;
        close(&mut w, "Piece").map_err(io)?;
        close(&mut w, "PolyData").map_err(io)?;
        close(&mut w, "VTKFile").map_err(io)?;
        w.into_inner().flush().map_err(|e| e.to_string())
    })
}

/// Write the `run.pvd` collection of `frames` (time s, path relative to the collection).
pub fn write_pvd(path: &Path, frames: &[(f64, String)]) -> Result<(), ReportError> {
    with_temp(path, |file| {
        let mut w = Writer::new_with_indent(std::io::BufWriter::new(file), b' ', 2);
        let io = |e: std::io::Error| e.to_string();
        w.write_event(Event::Decl(BytesDecl::new("1.0", None, None))).map_err(io)?;
        open(&mut w, "VTKFile", &[("type", "Collection"), ("version", "0.1"), ("byte_order", "LittleEndian")]).map_err(io)?;
        open(&mut w, "Collection", &[]).map_err(io)?;
        for (t, f) in frames {
            let t = format!("{t:e}");
            let mut e = BytesStart::new("DataSet");
            e.extend_attributes([("timestep", t.as_str()), ("group", ""), ("part", "0"), ("file", f.as_str())]);
            w.write_event(Event::Empty(e)).map_err(io)?;
        }
        close(&mut w, "Collection").map_err(io)?;
        close(&mut w, "VTKFile").map_err(io)?;
        w.into_inner().flush().map_err(|e| e.to_string())
    })
}

/// A frame sink writing `frames/frame-NNNNN.vtp` under a folder.
pub struct VtpSink<'a> {
    dir: PathBuf,
    lattice: &'a Lattice,
    material: Material,
    times: Vec<f64>,
    /// Frames written: time and path relative to the folder.
    pub written: Vec<(f64, String)>,
}

impl<'a> VtpSink<'a> {
    /// Frames at `times_s` into `dir/frames/` (created).
    pub fn new(dir: &Path, lattice: &'a Lattice, material: Material, times_s: Vec<f64>) -> Result<Self, ReportError> {
        let frames = dir.join("frames");
        std::fs::create_dir_all(&frames).map_err(|e| ReportError::write(&frames, e))?;
        Ok(VtpSink { dir: dir.to_path_buf(), lattice, material, times: times_s, written: Vec::new() })
    }

    /// Write the `run.pvd` of the frames written so far.
    pub fn finish(&self) -> Result<(), ReportError> {
        write_pvd(&self.dir.join("run.pvd"), &self.written)
    }
}

impl FrameSink for VtpSink<'_> {
    fn frame(&mut self, f: &Frame) -> Result<(), String> {
        let rel = format!("frames/frame-{:05}.vtp", f.index);
        write_vtp(&self.dir.join(&rel), &frame_data(f, self.lattice, &self.material)).map_err(|e| e.to_string())?;
        self.written.push((f.t_s, rel));
        Ok(())
    }
    fn times_s(&self) -> &[f64] {
        &self.times
    }
}
