//! The built-ins that read the model rather than values: `ObjSearchRecursive` walks the
//! objects below a folder, so it is a method of the evaluator and not an entry of the table.

use crate::eval::{Evaluator, Value};
use crate::model::{ObjectId, ObjectKind};

impl Evaluator<'_> {
    /// `ObjSearchRecursive(&folder, "pattern" [, "Class" [, depth]])`: pointers to the objects
    /// declared below the folder (depth first, in declaration order) whose names match the
    /// pattern (`*` and `?` wildcards) and whose class is the class or derives from it; `depth`
    /// levels at most when given. References are not followed (what they name is found where
    /// it is declared, if it is below the folder at all).
    pub(in crate::eval) fn search_recursive(&self, args: &[Value]) -> Value {
        let (Some(Value::Pointer(folder)), Some(Value::Str(pattern))) = (args.first(), args.get(1))
        else {
            return Value::Unknown;
        };
        let class = match args.get(2) {
            None => None,
            Some(Value::Str(class)) => Some(class.as_str()),
            Some(_) => return Value::Unknown,
        };
        let depth = match args.get(3) {
            None => usize::MAX,
            Some(value) => match value.as_number() {
                Some(d) if d >= 0.0 => d as usize,
                _ => return Value::Unknown,
            },
        };
        let Some(folder) = self.model.follow(*folder, self.catalog) else {
            return Value::Unknown;
        };
        let mut found = Vec::new();
        let mut stack: Vec<(ObjectId, usize)> = vec![(folder, 0)];
        while let Some((id, level)) = stack.pop() {
            if level < depth {
                let children = &self.model.object(id).children;
                for &child in children.iter().rev() {
                    let object = self.model.object(child);
                    if matches!(object.kind, ObjectKind::Declared | ObjectKind::Generated) {
                        stack.push((child, level + 1));
                    }
                }
            }
            // Pre-order: an object before what it holds; the folder itself is not a result.
            if id != folder {
                let object = self.model.object(id);
                if glob_match(pattern, &object.name)
                    && class.is_none_or(|c| self.catalog.is_subclass_of(&object.class, c))
                {
                    found.push(Value::Pointer(id));
                }
            }
            if found.len() > 1_000_000 {
                return Value::Unknown;
            }
        }
        Value::Array(found)
    }
}

/// Whether `name` matches `pattern`, where `*` stands for any run of characters and `?` for
/// one.
pub(in crate::eval) fn glob_match(pattern: &str, name: &str) -> bool {
    let (p, n): (Vec<char>, Vec<char>) = (pattern.chars().collect(), name.chars().collect());
    let (mut i, mut j) = (0, 0);
    let mut star: Option<(usize, usize)> = None;
    while j < n.len() {
        if i < p.len() && (p[i] == '?' || p[i] == n[j]) {
            i += 1;
            j += 1;
        } else if i < p.len() && p[i] == '*' {
            star = Some((i, j));
            i += 1;
        } else if let Some((si, sj)) = star {
            i = si + 1;
            j = sj + 1;
            star = Some((si, sj + 1));
        } else {
            return false;
        }
    }
    p[i..].iter().all(|c| *c == '*')
}
