//! Pictures and frames of one run, and replaying a study's run: the VTK frames read back by a
//! second parser written here (quick-xml and base64, not the writer's code), with point and
//! line counts and the break times checked against the run; a replay checked bit for bit
//! against the journal.

mod common;
use common::*;
use base64::Engine;
use quick_xml::events::Event;
use std::collections::HashMap;
use std::path::Path;




/// A parsed `.vtp`: the Piece's counts and every DataArray decoded to f64.
struct Vtp {
    points: usize,
    lines: usize,
    arrays: HashMap<String, Vec<f64>>,
}

fn decode(ty: &str, b64: &str) -> Vec<f64> {
    let raw = base64::engine::general_purpose::STANDARD.decode(b64.trim()).unwrap();
    let n = u32::from_le_bytes(raw[..4].try_into().unwrap()) as usize;
    let data = &raw[4..4 + n];
    match ty {
        "Float32" => data.chunks_exact(4).map(|c| f32::from_le_bytes(c.try_into().unwrap()) as f64).collect(),
        "Float64" => data.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect(),
        "Int32" => data.chunks_exact(4).map(|c| i32::from_le_bytes(c.try_into().unwrap()) as f64).collect(),
        "UInt8" => data.iter().map(|&b| b as f64).collect(),
        other => panic!("unexpected type {other}"),
    }
}

fn read_vtp(path: &Path) -> Vtp {
    let text = std::fs::read_to_string(path).unwrap();
    let mut r = quick_xml::Reader::from_str(&text);
    let (mut points, mut lines) = (0, 0);
    let mut arrays = HashMap::new();
    let mut current: Option<(String, String)> = None;
    loop {
        match r.read_event().unwrap() {
            Event::Start(e) => {
                let attr = |k: &str| e.try_get_attribute(k).unwrap().map(|a| a.value.to_string());
                match e.name().as_ref() {
                    "Piece" => {
                        points = attr("NumberOfPoints").unwrap().parse().unwrap();
                        lines = attr("NumberOfLines").unwrap().parse().unwrap();
                    }
                    "DataArray" => {
                        assert_eq!(attr("format").as_deref(), Some("binary"));
                        current = Some((attr("Name").unwrap(), attr("type").unwrap()));
                    }
                    _ => {}
                }
            }
            Event::Text(t) => {
                if let Some((name, ty)) = current.take() {
                    arrays.insert(name, decode(&ty, &t.into_inner()));
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    Vtp { points, lines, arrays }
}

#[test]
fn run_out_writes_pictures_and_frames_that_read_back() {
    let d = tmp("pictures", "frames");
    let scene = d.join("scene.toml");
    std::fs::write(&scene, "lattice = \"honeycomb\"\nnx = 12\ncrack_cells = 3\n").unwrap();
    let out = d.join("out");
    let o = brittle().arg("run").arg(&scene).arg("--out").arg(&out).arg("--frames").arg("4").output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["run.json", "crack.svg", "front.svg", "energy.svg", "run.pvd"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    let particles = r["particles"].as_u64().unwrap() as usize;
    let bonds = r["bonds"].as_u64().unwrap() as usize;
    let broken = r["broken_bonds"].as_u64().unwrap() as usize;
    let pvd = std::fs::read_to_string(out.join("run.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), 4);
    let frames: Vec<Vtp> = (0..4).map(|k| read_vtp(&out.join(format!("frames/frame-{k:05}.vtp")))).collect();
    let mut break_times: Vec<f64> = Vec::new();
    let mut intact_before = bonds;
    let mut newly_total = 0;
    for f in &frames {
        assert_eq!(f.points, particles);
        assert_eq!(f.arrays["Points"].len(), 3 * particles);
        assert_eq!(f.arrays["displacement"].len(), 3 * particles);
        assert_eq!(f.arrays["rotation"].len(), particles);
        let flags = &f.arrays["broken"];
        assert_eq!(flags.len(), f.lines);
        let newly = flags.iter().filter(|&&b| b == 1.0).count();
        // A frame's lines are the bonds intact at the previous frame: those still intact, then
        // those broken since (flagged).
        assert_eq!(f.lines, intact_before, "lines of a frame");
        intact_before -= newly;
        newly_total += newly;
        let t = &f.arrays["break_time_s"];
        break_times.extend(flags.iter().zip(t).filter(|(&b, _)| b == 1.0).map(|(_, &t)| t));
        // Points are the reference positions moved by the displacement: z = 0, and Ψ/Ψ0 < 1 on
        // every bond that is still intact (a bond at Ψ0 breaks).
        assert!(f.arrays["Points"].chunks(3).all(|p| p[2] == 0.0));
        assert!(flags.iter().zip(&f.arrays["psi_over_psi0"]).filter(|(&b, _)| b == 0.0).all(|(_, &p)| p <= 1.0)); // single precision: Ψ/Ψ0 just below 1 may round to 1
    }
    // The last frame is at the last step: every break is in some frame, at the run's times.
    assert_eq!(intact_before, bonds - broken);
    // Counted apart: the frames' flagged bonds are run.json's broken bonds and its break list.
    assert_eq!(newly_total, broken, "bonds flagged broken over the frames");
    assert_eq!(r["history"]["break_t_s"].as_array().unwrap().len(), broken, "breaks in the history");
    let mut want: Vec<f64> = r["history"]["break_t_s"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    want.sort_by(f64::total_cmp);
    break_times.sort_by(f64::total_cmp);
    assert_eq!(break_times, want);
    let crack = std::fs::read_to_string(out.join("crack.svg")).unwrap();
    assert!(crack.contains(" mm</text>"), "scale bar");
    assert!(crack.contains("scene.toml"), "the run's identity in the caption");
}

#[test]
fn replay_reproduces_the_journal_bit_for_bit() {
    let d = tmp("pictures", "replay");
    let study = d.join("s.toml");
    std::fs::write(&study, "description = \"replay\"\nseed = 3\nlevels = [0.0, 0.08]\nrealisations = 2\ncracks = [3, 5]\n[scene]\nlattice = \"honeycomb\"\nnx = 10\n").unwrap();
    let out = d.join("out");
    let o = brittle().arg("study").arg(&study).arg("--out").arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let journal = std::fs::read_to_string(out.join("journal.jsonl")).unwrap();
    let line: serde_json::Value = journal.lines().map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap()).find(|v| v["id"] == "L0.08-R1-C5").unwrap();
    let o = brittle().arg("replay").arg(&out).arg("L0.08-R1-C5").output().unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{stdout}{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains("identical to the journal entry"), "{stdout}");
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("runs/L0.08-R1-C5/run.json")).unwrap()).unwrap();
    for k in ["status", "steps", "v_m_s", "tip_t_s", "tip_x_m", "ledger_closure", "psi0"] {
        assert_eq!(r[k], line["result"][k], "{k}");
    }
    // An id that is not in the study: exit 2, one line naming it.
    let o = brittle().arg("replay").arg(&out).arg("L9-R0-C1").output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("L9-R0-C1: no such run"));
}

#[test]
fn hammer_picture_marks_notch_rollers_and_hammer() {
    let d = tmp("pictures", "hammer");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let o = brittle().arg("study").arg(root.join("studies/hammer.toml")).arg("--quick").arg("--out").arg(&d).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let svg = std::fs::read_to_string(d.join("crack.svg")).unwrap();
    assert_eq!(svg.matches(">roller</text>").count(), 2);
    assert!(svg.contains(">notch a0 = "), "notch");
    assert!(svg.contains(">hammer (10 particles)</text>"), "hammer");
}
