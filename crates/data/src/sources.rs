//! Finding the clips of a dataset folder and their labels, for the three layouts stylemotion reads:
//! Bandai-Namco (`cfg/*.txt` + a JSON per clip), Xia (`{style}_{NN}_{take}.bvh` +
//! `xia_dataset.yml`) and a plain folder with `labels.csv` (`file,content,style`).

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::DataError;

/// Which on-disk layout a dataset folder uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Layout {
    BandaiNamco,
    Xia,
    LabelsCsv,
}

impl fmt::Display for Layout {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Layout::BandaiNamco => "Bandai-Namco",
            Layout::Xia => "Xia",
            Layout::LabelsCsv => "labels.csv",
        })
    }
}

/// One labelled clip on disk.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ClipSource {
    pub path: PathBuf,
    /// The file name without extension: unique within a dataset and stable across machines.
    pub name: String,
    pub content: String,
    pub style: String,
}

/// The clips of a dataset folder, plus every problem met while listing them (a clip with a
/// missing or unreadable label is reported and skipped; the rest still load).
#[derive(Clone, Debug, Default)]
pub struct SourceList {
    pub clips: Vec<ClipSource>,
    pub problems: Vec<String>,
    /// Files whose contents decide the labels (label tables, JSON, YAML, CSV), for the cache key.
    pub label_files: Vec<PathBuf>,
}

/// Distance units per metre of a layout's skeleton, where the layout fixes it.
pub fn known_units_per_metre(layout: Layout) -> Option<f64> {
    match layout {
        Layout::BandaiNamco => Some(100.0),
        // The CMU skeleton's unit is 0.45 inch scaled: 1 unit = 0.056444 m.
        Layout::Xia => Some(1.0 / 0.056444),
        Layout::LabelsCsv => None,
    }
}

/// Recognises the layout of `dir`, or says what was expected.
pub fn detect_layout(dir: &Path) -> Result<Layout, DataError> {
    if !dir.is_dir() {
        return Err(DataError::file(dir, "not a folder"));
    }
    if dir.join("labels.csv").is_file() {
        return Ok(Layout::LabelsCsv);
    }
    if dir.join("xia_dataset.yml").is_file() {
        return Ok(Layout::Xia);
    }
    if !bandai_parts(dir).is_empty() {
        return Ok(Layout::BandaiNamco);
    }
    Err(DataError::file(
        dir,
        "no dataset found: expected `labels.csv` (file,content,style), `xia_dataset.yml`, or Bandai-Namco's `cfg/` and `data/` folders (directly or in `dataset-*/`)",
    ))
}

/// Lists the clips of `dir` in a stable order (by name).
pub fn list_clips(dir: &Path) -> Result<(Layout, SourceList), DataError> {
    let layout = detect_layout(dir)?;
    let mut list = match layout {
        Layout::BandaiNamco => list_bandai(dir),
        Layout::Xia => list_xia(dir)?,
        Layout::LabelsCsv => list_csv(dir)?,
    };
    list.clips.sort_by(|a, b| a.name.cmp(&b.name));
    for pair in list.clips.windows(2) {
        if pair[0].name == pair[1].name {
            list.problems.push(format!("{}: clip name `{}` appears twice", pair[1].path.display(), pair[1].name));
        }
    }
    list.clips.dedup_by(|a, b| a.name == b.name);
    Ok((layout, list))
}

/// Bandai-Namco folders: `dir` itself or its `dataset-*` sub-folders that hold `cfg/` and `data/`.
fn bandai_parts(dir: &Path) -> Vec<PathBuf> {
    let is_part = |d: &Path| d.join("cfg/content_label.txt").is_file() && d.join("data").is_dir();
    if is_part(dir) {
        return vec![dir.to_path_buf()];
    }
    let mut parts: Vec<PathBuf> = sorted_entries(dir).into_iter().filter(|p| is_part(p)).collect();
    parts.sort();
    parts
}

fn sorted_entries(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> =
        std::fs::read_dir(dir).map(|rd| rd.filter_map(|e| e.ok().map(|e| e.path())).collect()).unwrap_or_default();
    v.sort();
    v
}

/// Label names of a Bandai-Namco table, with the `dataset-N_` prefix dropped so that both
/// datasets' vocabularies merge by name.
fn read_label_table(path: &Path) -> Result<Vec<String>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    Ok(text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .map(|l| match l.split_once('_') {
            Some((prefix, rest)) if prefix.starts_with("dataset-") => rest.to_string(),
            _ => l.to_string(),
        })
        .collect())
}

fn list_bandai(dir: &Path) -> SourceList {
    #[derive(Deserialize)]
    struct Labels {
        content: usize,
        style: usize,
    }
    let mut list = SourceList::default();
    for part in bandai_parts(dir) {
        let tables = (
            read_label_table(&part.join("cfg/content_label.txt")),
            read_label_table(&part.join("cfg/style_label.txt")),
        );
        let (contents, styles) = match tables {
            (Ok(c), Ok(s)) => (c, s),
            (Err(e), _) | (_, Err(e)) => {
                list.problems.push(e);
                continue;
            }
        };
        list.label_files.push(part.join("cfg/content_label.txt"));
        list.label_files.push(part.join("cfg/style_label.txt"));
        for bvh in sorted_entries(&part.join("data")).into_iter().filter(|p| has_extension(p, "bvh")) {
            let json = bvh.with_extension("json");
            let labels = std::fs::read_to_string(&json)
                .map_err(|e| format!("{}: cannot read the label file: {e}", json.display()))
                .and_then(|t| serde_json::from_str::<Labels>(&t).map_err(|e| format!("{}: {e}", json.display())))
                .and_then(|l| match (contents.get(l.content), styles.get(l.style)) {
                    (Some(c), Some(s)) => Ok((c.clone(), s.clone())),
                    _ => Err(format!(
                        "{}: label index out of range (content {} of {}, style {} of {})",
                        json.display(),
                        l.content,
                        contents.len(),
                        l.style,
                        styles.len()
                    )),
                });
            match labels {
                Ok((content, style)) => {
                    list.label_files.push(json);
                    list.clips.push(ClipSource { name: file_stem(&bvh), path: bvh, content, style });
                }
                Err(e) => list.problems.push(e),
            }
        }
    }
    list
}

fn list_xia(dir: &Path) -> Result<SourceList, DataError> {
    #[derive(Deserialize)]
    struct XiaYaml {
        style_names: Vec<String>,
        content_full_names: Vec<String>,
        content_names: Vec<String>,
    }
    let yml = dir.join("xia_dataset.yml");
    let text = std::fs::read_to_string(&yml).map_err(|e| DataError::file(&yml, format!("cannot read: {e}")))?;
    let meta: XiaYaml = serde_yaml::from_str(&text).map_err(|e| DataError::file(&yml, e.to_string()))?;
    let mut list = SourceList { label_files: vec![yml.clone()], ..SourceList::default() };
    for bvh in sorted_entries(dir).into_iter().filter(|p| has_extension(p, "bvh")) {
        let name = file_stem(&bvh);
        let parsed = parse_xia_name(&name, &meta.style_names, &meta.content_full_names, &meta.content_names);
        match parsed {
            Ok((content, style)) => list.clips.push(ClipSource { path: bvh, name, content, style }),
            Err(e) => list.problems.push(format!("{}: {e}", bvh.display())),
        }
    }
    Ok(list)
}

/// `{style}_{NN}_{take}`: NN (1-based) indexes `content_full_names`, whose prefix before the
/// first `_` (`walk_lturn_s1` → `walk`) is the content label when it is one of `content_names`.
fn parse_xia_name(
    name: &str,
    styles: &[String],
    full: &[String],
    contents: &[String],
) -> Result<(String, String), String> {
    let parts: Vec<&str> = name.split('_').collect();
    let [style, nn, _take] = parts.as_slice() else {
        return Err("expected a name `{style}_{NN}_{take}`".into());
    };
    if !styles.iter().any(|s| s == style) {
        return Err(format!("style `{style}` is not in xia_dataset.yml's style_names"));
    }
    let idx: usize = nn.parse().map_err(|_| format!("content number `{nn}` is not a number"))?;
    let full_name = idx
        .checked_sub(1)
        .and_then(|i| full.get(i))
        .ok_or_else(|| format!("content number {idx} is outside 1..={}", full.len()))?;
    let content = full_name.split('_').next().unwrap_or(full_name);
    let content = contents.iter().find(|c| *c == content).unwrap_or(full_name);
    Ok((content.clone(), style.to_string()))
}

fn list_csv(dir: &Path) -> Result<SourceList, DataError> {
    let csv_path = dir.join("labels.csv");
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(&csv_path)
        .map_err(|e| DataError::file(&csv_path, format!("cannot read: {e}")))?;
    let headers = reader.headers().map_err(|e| DataError::at_line(&csv_path, 1, e.to_string()))?.clone();
    let col = |name: &str| {
        headers.iter().position(|h| h.eq_ignore_ascii_case(name)).ok_or_else(|| {
            let found = headers.iter().collect::<Vec<_>>().join(",");
            DataError::at_line(
                &csv_path,
                1,
                format!("the header must name the columns `file,content,style` (found `{found}`)"),
            )
        })
    };
    let (fc, cc, sc) = (col("file")?, col("content")?, col("style")?);
    let mut list = SourceList { label_files: vec![csv_path.clone()], ..SourceList::default() };
    for (i, record) in reader.records().enumerate() {
        let line = i + 2;
        let record = match record {
            Ok(r) => r,
            Err(e) => {
                list.problems.push(format!("{}:{line}: {e}", csv_path.display()));
                continue;
            }
        };
        let field = |c: usize| record.get(c).unwrap_or("").to_string();
        let (file, content, style) = (field(fc), field(cc), field(sc));
        if file.is_empty() || content.is_empty() || style.is_empty() {
            list.problems.push(format!("{}:{line}: file, content and style must all be given", csv_path.display()));
            continue;
        }
        let path = dir.join(&file);
        if !path.is_file() {
            list.problems.push(format!("{}:{line}: clip `{}` does not exist", csv_path.display(), path.display()));
            continue;
        }
        list.clips.push(ClipSource { name: file_stem(&path), path, content, style });
    }
    Ok(list)
}

fn has_extension(p: &Path, ext: &str) -> bool {
    p.extension().is_some_and(|e| e.eq_ignore_ascii_case(ext))
}

fn file_stem(p: &Path) -> String {
    p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default()
}

/// Sorted label vocabularies of a clip list.
pub fn vocabularies(clips: &[ClipSource]) -> (Vec<String>, Vec<String>) {
    let mut contents: BTreeMap<&str, ()> = BTreeMap::new();
    let mut styles: BTreeMap<&str, ()> = BTreeMap::new();
    for c in clips {
        contents.insert(&c.content, ());
        styles.insert(&c.style, ());
    }
    (contents.keys().map(|s| s.to_string()).collect(), styles.keys().map(|s| s.to_string()).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(v: &[&str]) -> Vec<String> {
        v.iter().map(|x| x.to_string()).collect()
    }

    #[test]
    fn xia_names_map_to_content_groups() {
        let styles = s(&["angry", "neutral"]);
        let full = s(&["walk_s1", "walk_s2", "run", "trans_jump2walk"]);
        let contents = s(&["walk", "run", "trans"]);
        assert_eq!(parse_xia_name("angry_02_000", &styles, &full, &contents).unwrap(), ("walk".into(), "angry".into()));
        assert_eq!(
            parse_xia_name("neutral_04_001", &styles, &full, &contents).unwrap(),
            ("trans".into(), "neutral".into())
        );
        assert!(parse_xia_name("happy_01_000", &styles, &full, &contents).unwrap_err().contains("happy"));
        assert!(parse_xia_name("angry_09_000", &styles, &full, &contents).unwrap_err().contains("outside"));
        assert!(parse_xia_name("angry_x_000", &styles, &full, &contents).is_err());
        assert!(parse_xia_name("angry", &styles, &full, &contents).is_err());
    }

    #[test]
    fn csv_folders_report_bad_rows_and_keep_good_ones() {
        let dir = std::env::temp_dir().join(format!("stylemotion-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("a.bvh"), "x").unwrap();
        std::fs::write(
            dir.join("labels.csv"),
            "file,content,style\na.bvh,walk,proud\nmissing.bvh,walk,old\n,run,old\n",
        )
        .unwrap();
        let (layout, list) = list_clips(&dir).unwrap();
        assert_eq!(layout, Layout::LabelsCsv);
        assert_eq!(list.clips.len(), 1);
        assert_eq!(list.clips[0].content, "walk");
        assert_eq!(list.problems.len(), 2);
        assert!(
            list.problems[0].contains("labels.csv:3") && list.problems[0].contains("missing.bvh"),
            "{:?}",
            list.problems
        );
        assert!(list.problems[1].contains("labels.csv:4"), "{:?}", list.problems);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
