//! Which kind of file a TOML file is, from its keys, so that a study file given to `run` or a
//! scene file given to `study` gets a sentence saying which command it is for, and an unknown
//! `kind` names the valid ones.

use crate::Failure;

/// The kinds of input file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileKind {
    /// A strip study (`levels`, `cracks`, ...).
    Study,
    /// An accuracy study (`kind = "accuracy"`).
    Accuracy,
    /// A hammer study (`kind = "hammer"`).
    Hammer,
    /// A Kalthoff–Winkler study (`kind = "kalthoff-winkler"`).
    Kalthoff,
    /// A specimen study (`kind = "specimen"`).
    Specimen,
    /// A scene file.
    Scene,
}

/// The `kind` values a file may carry.
pub const KINDS: [&str; 4] = ["accuracy", "hammer", "kalthoff-winkler", "specimen"];

impl FileKind {
    /// Any of the study kinds.
    pub fn is_study(self) -> bool {
        self != FileKind::Scene
    }
    /// A scene file.
    pub fn is_scene(self) -> bool {
        self == FileKind::Scene
    }
}

/// Classify `text` (a malformed file is left to its parser, which names the error).
pub fn classify(text: &str, p: &str) -> Result<Option<FileKind>, Failure> {
    let Ok(t) = text.parse::<toml::Table>() else { return Ok(None) };
    if let Some(k) = t.get("kind") {
        return match k.as_str() {
            Some("accuracy") => Ok(Some(FileKind::Accuracy)),
            Some("hammer") => Ok(Some(FileKind::Hammer)),
            Some("kalthoff-winkler") => Ok(Some(FileKind::Kalthoff)),
            Some("specimen") => Ok(Some(FileKind::Specimen)),
            _ => Err(Failure::input(format!("{p}: kind: {k} is not one of {} (a strip study or a scene file has no kind)", KINDS.join(", ")))),
        };
    }
    if t.contains_key("levels") || t.contains_key("realisations") || t.contains_key("cracks") {
        return Ok(Some(FileKind::Study));
    }
    Ok(Some(FileKind::Scene))
}

/// Refuse a file that is not of the kind `ok` accepts, naming the command it is for.
pub fn expect(text: &str, p: &str, ok: fn(FileKind) -> bool, wanted: &str) -> Result<(), Failure> {
    match classify(text, p)? {
        Some(k) if !ok(k) => {
            let cmd = if k.is_scene() { "brittle run" } else { "brittle study" };
            let what = if k.is_scene() { "a scene file" } else { "a study file" };
            Err(Failure::input(format!("{p}: this is {what}, not {wanted}: use `{cmd}`")))
        }
        _ => Ok(()),
    }
}
