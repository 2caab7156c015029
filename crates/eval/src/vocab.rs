//! The labels that the dataset, the model and the classifiers share, matched by name.
//!
//! A dataset can gain labels after a model or its classifiers were trained (Bandai-Namco's
//! dataset 2 gained contents). `eval` then scores the labels all three know, says which it left
//! out, and translates each label to the model's index (to condition on) and the classifiers'
//! (to score against).

use crate::error::{EvalError, Result};

/// One label kind (contents or styles) across the three vocabularies.
#[derive(Clone, Debug, PartialEq)]
struct Kind {
    /// Per dataset index: (model index, classifier index) when all three know the name.
    map: Vec<Option<(usize, usize)>>,
    left_out: Vec<String>,
}

impl Kind {
    fn new(what: &str, data: &[String], model: &[String], classifiers: &[String]) -> Result<Kind> {
        let index = |list: &[String], name: &String| list.iter().position(|l| l == name);
        let map: Vec<Option<(usize, usize)>> =
            data.iter().map(|name| Some((index(model, name)?, index(classifiers, name)?))).collect();
        let mut left_out = Vec::new();
        for name in data.iter().chain(model).chain(classifiers) {
            let everywhere = data.contains(name) && model.contains(name) && classifiers.contains(name);
            if !everywhere && !left_out.contains(name) {
                left_out.push(name.clone());
            }
        }
        if map.iter().all(Option::is_none) {
            return Err(EvalError::Mismatch(format!(
                "the dataset, the model and the classifiers share no {what} (dataset {data:?}, model {model:?}, \
                 classifiers {classifiers:?})"
            )));
        }
        Ok(Kind { map, left_out })
    }
}

/// Contents and styles shared by the dataset, the model and the classifiers.
#[derive(Clone, Debug, PartialEq)]
pub struct SharedLabels {
    contents: Kind,
    styles: Kind,
}

impl SharedLabels {
    /// Matches the three vocabularies; refuses when no content or no style is shared.
    pub fn new(
        data: (&[String], &[String]),
        model: (&[String], &[String]),
        classifiers: (&[String], &[String]),
    ) -> Result<Self> {
        Ok(Self {
            contents: Kind::new("content", data.0, model.0, classifiers.0)?,
            styles: Kind::new("style", data.1, model.1, classifiers.1)?,
        })
    }

    /// Whether a dataset (content, style) pair is scored.
    pub fn keeps(&self, label: (usize, usize)) -> bool {
        self.contents.map[label.0].is_some() && self.styles.map[label.1].is_some()
    }

    /// The model's (content, style) indices of a kept dataset pair.
    pub fn to_model(&self, label: (usize, usize)) -> (usize, usize) {
        (self.contents.map[label.0].expect("a kept content").0, self.styles.map[label.1].expect("a kept style").0)
    }

    /// The classifiers' (content, style) indices of a kept dataset pair.
    pub fn to_classifiers(&self, label: (usize, usize)) -> (usize, usize) {
        (self.contents.map[label.0].expect("a kept content").1, self.styles.map[label.1].expect("a kept style").1)
    }

    /// Dataset style indices that are scored.
    pub fn styles(&self) -> Vec<usize> {
        (0..self.styles.map.len()).filter(|&s| self.styles.map[s].is_some()).collect()
    }

    /// Labels some of the three lack, as `content NAME` / `style NAME` (empty when all agree).
    pub fn left_out(&self) -> Vec<String> {
        let contents = self.contents.left_out.iter().map(|n| format!("content {n}"));
        contents.chain(self.styles.left_out.iter().map(|n| format!("style {n}"))).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn labels_match_by_name_and_the_rest_is_named() {
        let data = (names(&["walk", "run", "wave"]), names(&["old", "proud"]));
        let model = (names(&["run", "walk", "wave"]), names(&["proud", "old"]));
        let cls = (names(&["walk", "run"]), names(&["old", "proud", "sad"]));
        let s = SharedLabels::new((&data.0, &data.1), (&model.0, &model.1), (&cls.0, &cls.1)).unwrap();
        assert!(s.keeps((0, 1)) && !s.keeps((2, 0)));
        // walk is the model's 1 and the classifiers' 0; proud the model's 0 and the classifiers' 1.
        assert_eq!(s.to_model((0, 1)), (1, 0));
        assert_eq!(s.to_classifiers((0, 1)), (0, 1));
        assert_eq!(s.styles(), vec![0, 1]);
        assert_eq!(s.left_out(), names(&["content wave", "style sad"]));
    }

    #[test]
    fn nothing_shared_is_refused() {
        let a = names(&["walk"]);
        let b = names(&["kick"]);
        let styles = names(&["old"]);
        let e = SharedLabels::new((&a, &styles), (&a, &styles), (&b, &styles)).unwrap_err().to_string();
        assert!(e.contains("share no content"), "{e}");
    }
}
