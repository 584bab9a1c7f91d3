//! `--output FILE.anydata.h5` (or `.h5`): a run's Output series in the layout of AnyBody's
//! "Save data" of a study's `Output` folder (docs/contracts.md §3 says what is known of that
//! layout and where this writer differs).
//!
//! The series are keyed by the absolute names of objects in the model
//! (`Main.ArmModel.Muscles.BicepsLong.Fm`); AnyBody names them as they are reached from the
//! study (`Main.ArmStudy.Output.Model.Muscles.BicepsLong.Fm`, through the study's
//! `AnyFolder &Model = .ArmModel;`). [`StudyTree`] is that mapping, read from the loaded model;
//! [`anydata_bytes`] lays the series out with it and builds the file's bytes.

use std::collections::BTreeMap;

use engine::analysis::Analysis;
use engine::catalog::catalog;
use engine::mech::{self, Outputs, Series, Shape};
use engine::model::ObjectKind;
use hdf5_pure::{AttrValue, FileBuilder, GroupBuilder};

/// The file extensions that choose this format (compared without regard to case).
pub fn is_anydata_path(path: &std::path::Path) -> bool {
    path.extension()
        .and_then(|ext| ext.to_str())
        .is_some_and(|ext| ext.eq_ignore_ascii_case("h5"))
}

/// How a study reaches the objects of the model: its own absolute name, and its members that
/// are references (`AnyFolder &Model = .ArmModel;`), in declaration order.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyTree {
    /// `Main.ArmStudy`.
    pub study: String,
    /// `("Model", "Main.ArmModel")`: the member's name and the absolute name of its target.
    pub references: Vec<(String, String)>,
}

impl StudyTree {
    /// The tree of the study that ran `operation` (`Main.ArmStudy.InverseDynamics`); a study
    /// that is not found has no references, so its series go under their own names.
    pub fn of_operation(analysis: &Analysis, operation: &str) -> StudyTree {
        let study = operation
            .rsplit_once('.')
            .map_or(operation, |(study, _)| study)
            .to_owned();
        let model = &analysis.model;
        let mut references = Vec::new();
        if let Some(id) = mech::find_object(model, catalog(), &study) {
            for &child in &model.object(id).children {
                let object = model.object(child);
                if object.kind != ObjectKind::Reference {
                    continue;
                }
                if let Some(target) = model.follow(child, catalog()) {
                    references.push((object.name.to_string(), model.absolute_name(target)));
                }
            }
        }
        StudyTree { study, references }
    }

    /// The places series can come from, in the order AnyBody meets them: the study's own
    /// members first, then each reference. The first element of each pair is the path under
    /// `Output` (empty for the study itself).
    fn homes(&self) -> Vec<(Vec<&str>, &str)> {
        let mut homes = vec![(Vec::new(), self.study.as_str())];
        homes.extend(
            self.references
                .iter()
                .map(|(name, target)| (vec![name.as_str()], target.as_str())),
        );
        homes
    }

    /// The absolute name of the `Output` folder: `Main.ArmStudy.Output`.
    fn output_name(&self) -> String {
        format!("{}.Output", self.study)
    }
}

/// `name` relative to `prefix` (`Main.A.B` in `Main.A` is `["B"]`), if it is `prefix` or
/// lies in it.
fn relative<'a>(name: &'a str, prefix: &str) -> Option<Vec<&'a str>> {
    if name == prefix {
        return Some(Vec::new());
    }
    let rest = name.strip_prefix(prefix)?.strip_prefix('.')?;
    Some(rest.split('.').collect())
}

/// One entry of the tree to write.
enum Node<'a> {
    /// A folder of the Output tree.
    Folder(BTreeMap<String, Node<'a>>),
    /// A series.
    Data(&'a Series),
    /// An object met a second time: an empty group naming where the first one is.
    Reference(String),
}

impl<'a> Node<'a> {
    /// Puts `node` at `path` under this folder, making the folders on the way; a place that
    /// is taken (or a path through a reference or a series) keeps what it has.
    fn insert(&mut self, path: &[&str], node: Node<'a>) {
        let (Node::Folder(children), Some((first, rest))) = (self, path.split_first()) else {
            return;
        };
        if rest.is_empty() {
            children.entry((*first).to_owned()).or_insert(node);
            return;
        }
        children
            .entry((*first).to_owned())
            .or_insert_with(|| Node::Folder(BTreeMap::new()))
            .insert(rest, node);
    }
}

/// The Output tree of `series` as AnyBody's study reaches it.
fn layout<'a>(tree: &StudyTree, series: &'a Outputs) -> Node<'a> {
    let mut root = Node::Folder(BTreeMap::new());
    let homes = tree.homes();
    let output = tree.output_name();
    let complete = |path: &[&str]| {
        std::iter::once(output.as_str())
            .chain(path.iter().copied())
            .collect::<Vec<_>>()
            .join(".")
    };
    // A target that an earlier place already reaches is written once, there; AnyBody writes the
    // later sight of it as an `AnyRefObject` group whose `RefTarget` names the first.
    for (later, (later_path, later_target)) in homes.iter().enumerate() {
        for (earlier_path, earlier_target) in &homes[..later] {
            if let Some(inside) = relative(later_target, earlier_target) {
                let target = [earlier_path.as_slice(), &inside].concat();
                root.insert(later_path, Node::Reference(complete(&target)));
            } else if let Some(inside) = relative(earlier_target, later_target) {
                let at = [later_path.as_slice(), &inside].concat();
                root.insert(&at, Node::Reference(complete(earlier_path)));
            }
        }
    }
    for (name, values) in series.iter() {
        if name == "t" {
            root.insert(&["Abscissa", "t"], Node::Data(values));
            continue;
        }
        // A series already named as the Output tree names it (`Main.ArmStudy.Output.Model...`)
        // is at that place; the others are found through the places the study reaches.
        let home = relative(name, &output)
            .filter(|inside| !inside.is_empty())
            .or_else(|| {
                homes.iter().find_map(|(path, target)| {
                    relative(name, target).map(|inside| [path.as_slice(), &inside].concat())
                })
            });
        // Outside every place the study reaches (not expected of a study's own series): under
        // the name it has below `Main`, so that nothing the run recorded is lost.
        let path = home.unwrap_or_else(|| name.split('.').skip(1).collect());
        if !path.is_empty() {
            root.insert(&path, Node::Data(values));
        }
    }
    root
}

/// The `ClassName`, `CompleteName` and `Name` attributes every object of the file has.
fn object_attrs(class: &str, complete: &str, name: &str) -> [(&'static str, AttrValue); 3] {
    [
        ("ClassName", AttrValue::AsciiString(class.to_owned())),
        ("CompleteName", AttrValue::AsciiString(complete.to_owned())),
        ("Name", AttrValue::AsciiString(name.to_owned())),
    ]
}

/// Writes the children of a folder into `group`; `complete` is the folder's absolute name.
fn write_children(group: &mut GroupBuilder, children: &BTreeMap<String, Node<'_>>, complete: &str) {
    for (name, node) in children {
        let complete = format!("{complete}.{name}");
        match node {
            Node::Folder(grandchildren) => {
                let class = if complete.ends_with(".Output.Abscissa") {
                    "AnyAbscissaFolder"
                } else {
                    "AnyFolder"
                };
                let mut child = group.create_group(name);
                for (key, value) in object_attrs(class, &complete, name) {
                    child.set_attr(key, value);
                }
                write_children(&mut child, grandchildren, &complete);
                group.add_group(child.finish());
            }
            Node::Reference(target) => {
                let mut child = group.create_group(name);
                for (key, value) in object_attrs("AnyRefObject", &complete, name) {
                    child.set_attr(key, value);
                }
                child.set_attr("RefTarget", AttrValue::AsciiString(target.clone()));
                group.add_group(child.finish());
            }
            Node::Data(series) => write_series(group, name, series, &complete),
        }
    }
}

/// Writes one series as a dataset with time as its first dimension; a series of values that
/// are no numbers of one shape (unknown values) has no HDF5 form and is left out.
fn write_series(group: &mut GroupBuilder, name: &str, series: &Series, complete: &str) {
    let (Some(shape), Some(values)) = (series.shape(), series.values()) else {
        return;
    };
    let steps = series.len() as u64;
    let (dims, class) = match shape {
        Shape::Scalar => (vec![steps], "AnyOutputFloat"),
        Shape::Count => (vec![steps], "AnyInt"),
        Shape::Vector(n) => (vec![steps, *n as u64], "AnyOutputFloat"),
        Shape::Matrix(rows, columns) => {
            (vec![steps, *rows as u64, *columns as u64], "AnyOutputFloat")
        }
    };
    let dataset = group.create_dataset(name);
    if *shape == Shape::Count {
        let counts: Vec<i32> = values.iter().map(|&x| x as i32).collect();
        dataset.with_i32_data(&counts);
    } else {
        dataset.with_f64_data(values);
    }
    dataset.with_shape(&dims);
    for (key, value) in object_attrs(class, complete, name) {
        dataset.set_attr(key, value);
    }
}

/// The bytes of the `.anydata.h5` file of `series`, laid out as `tree`'s study reaches them.
pub fn anydata_bytes(tree: &StudyTree, series: &Outputs) -> Result<Vec<u8>, String> {
    let Node::Folder(children) = layout(tree, series) else {
        return Err("the Output tree is no folder".to_owned());
    };
    let output = tree.output_name();
    let mut builder = FileBuilder::new();
    let mut group = builder.create_group("Output");
    for (key, value) in object_attrs("AnyOutputFolder", &output, "Output") {
        group.set_attr(key, value);
    }
    group.set_attr("FileType", AttrValue::AsciiString("Tree".to_owned()));
    write_children(&mut group, &children, &output);
    builder.add_group(group.finish());
    builder
        .finish()
        .map_err(|error| format!("cannot lay out the HDF5 file: {error}"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use engine::mech::Row;

    fn tree() -> StudyTree {
        StudyTree {
            study: "Main.Study".to_owned(),
            references: vec![
                ("Model".to_owned(), "Main.Arm".to_owned()),
                ("Muscles".to_owned(), "Main.Arm.Muscles".to_owned()),
            ],
        }
    }

    fn outputs() -> Outputs {
        let mut outputs = Outputs::default();
        for step in 0..3 {
            let x = step as f64;
            outputs.push("t".to_owned(), x * 0.5);
            outputs.push("Main.Study.MaxMuscleActivity".to_owned(), x);
            outputs.push("Main.Arm.Muscles.M.Fm".to_owned(), 10.0 * x);
            outputs.push("Main.Arm.Seg.r".to_owned(), vec![x, 1.0, 2.0]);
            outputs.push("Main.Arm.Seg.Axes".to_owned(), axes(x));
            outputs.push("Main.Elsewhere.Pos".to_owned(), vec![x]);
            outputs.push("Main.Arm.Seg.Empty".to_owned(), Vec::<f64>::new());
            outputs.push("Main.Study.Output.Model.Seg.Ekin".to_owned(), x);
        }
        outputs
    }

    /// A step's 3×3 matrix, with `x` in its first element.
    fn axes(x: f64) -> Row {
        let values = vec![x, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        Row::Numbers(Shape::Matrix(3, 3), values)
    }

    #[test]
    fn the_series_read_back_in_the_output_tree() -> Result<(), Box<dyn std::error::Error>> {
        let bytes = anydata_bytes(&tree(), &outputs())?;
        let file = hdf5_pure::File::from_bytes(bytes)?;
        let fm = file.dataset("Output/Model/Muscles/M/Fm")?;
        assert_eq!(fm.shape()?, vec![3]);
        assert_eq!(fm.read_f64()?, vec![0.0, 10.0, 20.0]);
        let r = file.dataset("Output/Model/Seg/r")?;
        assert_eq!(r.shape()?, vec![3, 3]);
        assert_eq!(r.read_f64()?[3..6], [1.0, 1.0, 2.0]);
        assert_eq!(
            file.dataset("Output/Abscissa/t")?.read_f64()?,
            [0.0, 0.5, 1.0]
        );
        assert_eq!(file.dataset("Output/MaxMuscleActivity")?.shape()?, vec![3]);
        let axes = file.dataset("Output/Model/Seg/Axes")?;
        assert_eq!(axes.shape()?, vec![3, 3, 3]);
        assert_eq!(axes.read_f64()?[9], 1.0);
        assert_eq!(file.dataset("Output/Elsewhere/Pos")?.shape()?, vec![3, 1]);
        assert_eq!(file.dataset("Output/Model/Seg/Empty")?.shape()?, vec![3, 0]);
        assert_eq!(file.dataset("Output/Model/Seg/Ekin")?.shape()?, vec![3]);
        let attrs = file.dataset("Output/Model/Muscles/M/Fm")?.attrs()?;
        assert_eq!(
            attrs["CompleteName"].as_str(),
            Some("Main.Study.Output.Model.Muscles.M.Fm")
        );
        assert_eq!(attrs["ClassName"].as_str(), Some("AnyOutputFloat"));
        let root = file.group("Output")?.attrs()?;
        assert_eq!(root["FileType"].as_str(), Some("Tree"));
        assert_eq!(root["ClassName"].as_str(), Some("AnyOutputFolder"));
        let reference = file.group("Output/Muscles")?.attrs()?;
        assert_eq!(reference["ClassName"].as_str(), Some("AnyRefObject"));
        assert_eq!(
            reference["RefTarget"].as_str(),
            Some("Main.Study.Output.Model.Muscles")
        );
        Ok(())
    }

    #[test]
    fn a_folder_an_earlier_reference_reaches_is_a_reference_inside_a_later_one() {
        let tree = StudyTree {
            study: "Main.Study".to_owned(),
            references: vec![
                ("Muscles".to_owned(), "Main.Arm.Muscles".to_owned()),
                ("Model".to_owned(), "Main.Arm".to_owned()),
            ],
        };
        let outputs = outputs();
        let Node::Folder(root) = layout(&tree, &outputs) else {
            panic!("the root is a folder");
        };
        let Some(Node::Folder(model)) = root.get("Model") else {
            panic!("Model is a folder");
        };
        assert!(
            matches!(model.get("Muscles"), Some(Node::Reference(target)) if target == "Main.Study.Output.Muscles")
        );
        assert!(matches!(root.get("Muscles"), Some(Node::Folder(_))));
    }
}
