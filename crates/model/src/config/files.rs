//! Between configs and what older builds wrote: the upgrade of renamed fields, and the
//! field-by-field differences a refused model file or warm start names.

use serde::Serialize;

/// Rewrites a config written by an older build into today's fields, in place:
/// - `net.noise_skip` (and `findlay_net.noise_skip`) moved to `diffusion.noise_skip` when the
///   diffusion took over the skip; such files predate the prediction choice, so they are ε-models.
/// - `findlay_net` is gone: a `findlay` config's network is its `net`, the others never used it.
///
/// Fields added since (the schedule, the prediction target, the output path, the denoising
/// weighting) have serde defaults that mean what those older builds did.
pub fn upgrade(value: &mut serde_json::Value) {
    let mut skip = None;
    for net in ["net", "findlay_net"] {
        if let Some(old) = value.get_mut(net).and_then(|n| n.as_object_mut()).and_then(|n| n.remove("noise_skip")) {
            skip = skip.or(old.as_bool());
        }
    }
    if let (Some(skip), Some(diffusion)) = (skip, value.get_mut("diffusion").and_then(|d| d.as_object_mut())) {
        diffusion.entry("noise_skip").or_insert(serde_json::Value::Bool(skip));
    }
    // `findlay_net` was carried by every config; the `findlay` baseline now holds its network in `net`.
    if let Some(config) = value.as_object_mut() {
        if let Some(findlay_net) = config.remove("findlay_net") {
            if config.get("variant").and_then(|v| v.as_str()) == Some("findlay") {
                config.insert("net".into(), findlay_net);
            }
        }
    }
}

/// Field-by-field differences of two values' JSON forms.
pub(crate) fn diff_serialised<T: Serialize>(a: &T, b: &T) -> Vec<String> {
    let a = serde_json::to_value(a).expect("serialisable");
    let b = serde_json::to_value(b).expect("serialisable");
    let mut out = Vec::new();
    diff_values("", &a, &b, &mut out);
    out
}

fn diff_values(path: &str, a: &serde_json::Value, b: &serde_json::Value, out: &mut Vec<String>) {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                let p = if path.is_empty() { k.clone() } else { format!("{path}.{k}") };
                match (x.get(k), y.get(k)) {
                    (Some(u), Some(v)) => diff_values(&p, u, v, out),
                    (u, v) => {
                        let show = |x: Option<&Value>| x.map_or_else(|| "absent".to_string(), Value::to_string);
                        out.push(format!("{p}: {} != {}", show(u), show(v)))
                    }
                }
            }
        }
        _ if a != b => out.push(format!("{path}: {a} != {b}")),
        _ => {}
    }
}
