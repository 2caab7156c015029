//! Label names to model indices: a content by name, and a style or a blend of styles
//! (`angry=0.5,old=0.5`) to a row of weights over the style table. `none` names the
//! unconditional row of either table.

use crate::error::{GenerateError, Result};

fn unknown(kind: &'static str, name: &str, known: &[String]) -> GenerateError {
    GenerateError::UnknownLabel { kind, name: name.to_string(), known: known.to_vec() }
}

/// The index of content `name` among `contents`; `none` gives `contents.len()`.
pub fn content_index(contents: &[String], name: &str) -> Result<usize> {
    if name == "none" {
        return Ok(contents.len());
    }
    contents.iter().position(|c| c == name).ok_or_else(|| unknown("content", name, contents))
}

/// Weights over the `styles.len() + 1` style rows for `spec`: one name (`old`), or
/// `name=weight` pairs separated by commas (`angry=0.5,old=0.5`), normalised to sum to 1 so that
/// the blend stays on the scale the network saw in training.
pub fn style_weights(styles: &[String], spec: &str) -> Result<Vec<f32>> {
    let mut w = vec![0.0f64; styles.len() + 1];
    for part in spec.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let (name, weight) = match part.split_once('=') {
            None => (part, 1.0),
            Some((n, v)) => {
                let v: f64 = v.trim().parse().map_err(|_| {
                    GenerateError::StyleBlend(format!("style weight `{v}` in `{part}` is not a number"))
                })?;
                if !v.is_finite() || v < 0.0 {
                    return Err(GenerateError::StyleBlend(format!(
                        "style weight in `{part}` must be a finite number ≥ 0"
                    )));
                }
                (n.trim(), v)
            }
        };
        let i = if name == "none" {
            styles.len()
        } else {
            styles.iter().position(|s| s == name).ok_or_else(|| unknown("style", name, styles))?
        };
        w[i] += weight;
    }
    let sum: f64 = w.iter().sum();
    if sum <= 0.0 {
        return Err(GenerateError::StyleBlend(format!(
            "style `{spec}` has no positive weight (give a style such as `old`, or a blend such as `angry=0.5,old=0.5`)"
        )));
    }
    Ok(w.iter().map(|v| (v / sum) as f32).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn names_and_blends() {
        let styles = names(&["angry", "old", "proud"]);
        assert_eq!(style_weights(&styles, "old").unwrap(), vec![0.0, 1.0, 0.0, 0.0]);
        assert_eq!(style_weights(&styles, "angry=1, old=3").unwrap(), vec![0.25, 0.75, 0.0, 0.0]);
        assert_eq!(style_weights(&styles, "none").unwrap(), vec![0.0, 0.0, 0.0, 1.0]);
        let e = style_weights(&styles, "happy").unwrap_err().to_string();
        assert!(e.contains("unknown style `happy`") && e.contains("angry, old, proud"), "{e}");
        assert!(style_weights(&styles, "old=-1").is_err());
        assert!(style_weights(&styles, "old=0").is_err());
        assert!(style_weights(&styles, "old=x").is_err());
        let contents = names(&["run", "walk"]);
        assert_eq!(content_index(&contents, "walk").unwrap(), 1);
        assert_eq!(content_index(&contents, "none").unwrap(), 2);
        let e = content_index(&contents, "swim").unwrap_err().to_string();
        assert!(e.contains("known contents: run, walk"), "{e}");
    }
}
