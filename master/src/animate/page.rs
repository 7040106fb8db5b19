//! The playback page: `assets/animate/page.html` filled with three.js
//! (`assets/three/three.min.js`), the page's script, the scene as JSON and
//! the frames, encoded compactly.
//!
//! Frames: each channel quantised to its scale (0.1 mm, 1 urad, ...),
//! delta-coded along the frames (smooth motion leaves small, repetitive
//! numbers), as little-endian int32, channel after channel, zlib-deflated,
//! base64. The page inflates them with the browser's DecompressionStream.

use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use base64::Engine;
use serde_json::json;

use super::Scene;

const TEMPLATE: &str = include_str!("../../assets/animate/page.html");
const PAGE_JS: &str = include_str!("../../assets/animate/page.js");
const THREE_JS: &str = include_str!("../../assets/three/three.min.js");

/// What was written.
#[derive(Debug, Clone, PartialEq)]
pub struct PageStats {
    pub path: PathBuf,
    pub frames: usize,
    /// Simulated time the frames span, s.
    pub duration: f64,
    /// Size of the page, bytes, and of its frame data (base64).
    pub bytes: u64,
    pub frame_bytes: u64,
    pub channels: usize,
}

impl PageStats {
    /// Frames per simulated second.
    pub fn frame_rate(&self) -> f64 {
        if self.duration > 0.0 {
            (self.frames.saturating_sub(1)) as f64 / self.duration
        } else {
            0.0
        }
    }
}

/// Quantise, delta-code, deflate and base64 the frames.
pub fn encode_frames(times: &[f64], values: &[Vec<f64>], scales: &[f64]) -> String {
    let mut raw = Vec::with_capacity(4 * times.len() * (values.len() + 1));
    let channels = std::iter::once((times, 1e-6))
        .chain(values.iter().zip(scales).map(|(v, &s)| (v.as_slice(), s)));
    for (series, scale) in channels {
        let mut last = 0i64;
        for &v in series {
            let q = (v / scale).round() as i64;
            let delta = (q - last).clamp(i64::from(i32::MIN), i64::from(i32::MAX));
            last += delta;
            raw.extend_from_slice(&(delta as i32).to_le_bytes());
        }
    }
    let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::best());
    z.write_all(&raw).expect("writing to memory");
    let deflated = z.finish().expect("writing to memory");
    base64::engine::general_purpose::STANDARD.encode(deflated)
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Text safe inside a <script> element: no `</script` can end it early.
fn script_safe(js: &str) -> String {
    js.replace("</script", "<\\/script")
        .replace("</SCRIPT", "<\\/SCRIPT")
}

/// Replace each `@NAME@` marker of the template by its value, in one pass
/// (values are not scanned again).
fn fill(template: &str, values: &[(&str, &str)]) -> String {
    let mut out =
        String::with_capacity(template.len() + values.iter().map(|(_, v)| v.len()).sum::<usize>());
    let mut rest = template;
    loop {
        let next = values
            .iter()
            .filter_map(|(k, v)| rest.find(&format!("@{k}@")).map(|at| (at, k.len() + 2, *v)))
            .min_by_key(|(at, _, _)| *at);
        match next {
            Some((at, len, value)) => {
                out.push_str(&rest[..at]);
                out.push_str(value);
                rest = &rest[at + len..];
            }
            None => {
                out.push_str(rest);
                return out;
            }
        }
    }
}

/// The page's text.
pub fn render(scene: &Scene, times: &[f64], values: &[Vec<f64>], notes: &[String]) -> String {
    let mut names = vec!["time".to_string()];
    let mut scales = vec![1e-6];
    for c in &scene.channels {
        names.push(c.name.clone());
        scales.push(c.scale);
    }
    let meta = json!({
        "title": scene.title,
        "root": scene.root,
        "frames": times.len(),
        "elements": scene.elements.iter().map(|e| json!({
            "name": e.name,
            "size": e.size,
            "note": e.note,
            "wheels": e.wheels.iter().map(|w| json!({"index": w.index, "radius": w.radius, "width": w.width})).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "hinges": scene.hinges.iter().map(|h| json!({
            "name": h.name, "from": [h.from.0, h.from.1], "to": [h.to.0, h.to.1],
        })).collect::<Vec<_>>(),
        "channels": names,
        "scales": scales,
    });
    // '<' only occurs inside JSON strings, where \u003c is the same text
    let meta = meta.to_string().replace('<', "\\u003c");
    let frames = encode_frames(times, values, &scales[1..]);
    let note = notes
        .iter()
        .map(|n| html_escape(n))
        .collect::<Vec<_>>()
        .join("<br>");
    let root = scene
        .elements
        .get(scene.root)
        .map(|e| e.name.as_str())
        .unwrap_or("");
    fill(
        TEMPLATE,
        &[
            ("TITLE", &html_escape(&scene.title)),
            ("NOTE", &note),
            ("ROOT", &html_escape(root)),
            ("THREE", &script_safe(THREE_JS)),
            ("SCENE", &meta),
            ("FRAMES", &frames),
            ("PAGE", &script_safe(PAGE_JS)),
        ],
    )
}

/// Write the page to `path` (through a temporary file, so a reader never
/// sees half a page).
pub fn write(
    path: &Path,
    scene: &Scene,
    times: &[f64],
    values: &[Vec<f64>],
    notes: &[String],
) -> io::Result<PageStats> {
    let text = render(scene, times, values, notes);
    let frame_bytes = encode_frames(
        times,
        values,
        &scene.channels.iter().map(|c| c.scale).collect::<Vec<_>>(),
    )
    .len() as u64;
    if let Some(dir) = path.parent()
        && !dir.as_os_str().is_empty()
    {
        fs::create_dir_all(dir)
            .map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", dir.display())))?;
    }
    let tmp = path.with_extension("html.tmp");
    fs::write(&tmp, &text)
        .map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", tmp.display())))?;
    fs::rename(&tmp, path)
        .map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", path.display())))?;
    Ok(PageStats {
        path: path.to_path_buf(),
        frames: times.len(),
        duration: times.last().copied().unwrap_or(0.0) - times.first().copied().unwrap_or(0.0),
        bytes: text.len() as u64,
        frame_bytes,
        channels: scene.channels.len() + 1,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markers_are_replaced_once_and_values_are_not_rescanned() {
        let out = fill("a @X@ b @Y@ c @X@", &[("X", "@Y@"), ("Y", "1")]);
        assert_eq!(out, "a @Y@ b 1 c @Y@");
    }

    #[test]
    fn scripts_cannot_close_their_element() {
        assert_eq!(script_safe("s = '</script>'"), "s = '<\\/script>'");
        // the shipped scripts need no change
        assert!(!THREE_JS.to_ascii_lowercase().contains("</script"));
        assert!(!PAGE_JS.to_ascii_lowercase().contains("</script"));
    }

    #[test]
    fn frames_round_trip_through_the_encoding() {
        // decode as the page does: base64, inflate, int32 deltas, running sums
        use std::io::Read;
        let times = [0.0, 0.04, 0.08];
        let values = vec![vec![1.0, 1.1123, 1.2], vec![-5000.0, 0.0, 12.34]];
        let scales = [1e-4, 0.1];
        let text = encode_frames(&times, &values, &scales);
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(text)
            .unwrap();
        let mut raw = Vec::new();
        flate2::read::ZlibDecoder::new(&bytes[..])
            .read_to_end(&mut raw)
            .unwrap();
        let ints: Vec<i32> = raw
            .chunks(4)
            .map(|c| i32::from_le_bytes(c.try_into().unwrap()))
            .collect();
        assert_eq!(ints.len(), 9);
        let decode = |c: usize, scale: f64| -> Vec<f64> {
            let mut acc = 0i64;
            ints[c * 3..c * 3 + 3]
                .iter()
                .map(|&d| {
                    acc += i64::from(d);
                    acc as f64 * scale
                })
                .collect()
        };
        for (a, b) in decode(0, 1e-6).iter().zip(times) {
            assert!((a - b).abs() < 1e-9);
        }
        for (c, scale) in scales.iter().enumerate() {
            for (a, b) in decode(c + 1, *scale).iter().zip(&values[c]) {
                assert!((a - b).abs() <= 0.5 * scale + 1e-12, "{a} vs {b}");
            }
        }
    }
}
