//! Expressions of the unit as owned data, so that the model can keep them after the tree is
//! gone, evaluate them lazily and resolve the names in them. Converted once from the unit's
//! syntax tree; every node keeps its range in the unit text.

use std::ops::Range;

use tree_sitter::Node;

/// A binary operator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BinaryOp {
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `*`
    Mul,
    /// `/`
    Div,
    /// `^`
    Pow,
    /// `==`
    Eq,
    /// `!=`
    Ne,
    /// `<`
    Lt,
    /// `>`
    Gt,
    /// `<=`
    Le,
    /// `>=`
    Ge,
    /// `&` or `&&`
    And,
    /// `|` or `||`
    Or,
}

/// A unary operator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UnaryOp {
    /// `-x`
    Neg,
    /// `+x`
    Plus,
    /// `!x`
    Not,
}

/// One segment of a path, with its range in the unit.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// The name.
    pub name: String,
    /// Unit range of the name.
    pub range: Range<u32>,
}

/// An expression.
#[derive(Debug, Clone, PartialEq)]
pub enum ExprKind {
    /// A number literal.
    Number(f64),
    /// A string literal's text, without quotes.
    Str(String),
    /// A name or path: `x`, `a.b.c`, `..Segs.UpperArm` (`dots` leading dots).
    Path {
        /// Number of leading dots.
        dots: u32,
        /// The names, at least one.
        segments: Vec<Segment>,
    },
    /// `{a, b, c}`.
    Array(Vec<Expr>),
    /// `-x`, `+x`, `!x`.
    Unary(UnaryOp, Box<Expr>),
    /// `a + b` and the other binary operators.
    Binary(BinaryOp, Box<Expr>, Box<Expr>),
    /// `f(a, b)`, `.Scale(x)`.
    Call(Box<Expr>, Vec<Expr>),
    /// `a[i]`.
    Index(Box<Expr>, Box<Expr>),
    /// `a'`.
    Transpose(Box<Expr>),
    /// `&path`: a pointer to an object.
    Pointer(Box<Expr>),
    /// `f(x).m`: a member of something that is not a plain path.
    Member(Box<Expr>, Vec<Segment>),
    /// `<ObjectName>`: a class-inserter placeholder.
    Placeholder(String),
    /// Text the parser could not make sense of (reported as a syntax error).
    Invalid,
}

/// An expression with its range in the unit text.
#[derive(Debug, Clone, PartialEq)]
pub struct Expr {
    /// What it is.
    pub kind: ExprKind,
    /// Unit range.
    pub range: Range<u32>,
}

fn range(node: Node<'_>) -> Range<u32> {
    node.start_byte() as u32..node.end_byte() as u32
}

fn text<'a>(node: Node<'_>, source: &'a str) -> &'a str {
    source.get(node.byte_range()).unwrap_or("")
}

/// Splits a path token (`a.b`, `..a.b`, or `. a` written with blanks) into leading dots and
/// segments.
pub fn split_path(token: &str, start: u32) -> (u32, Vec<Segment>) {
    let mut dots = 0;
    let mut segments = Vec::new();
    let mut offset = 0usize;
    let bytes = token.as_bytes();
    while offset < bytes.len() && (bytes[offset] == b'.' || bytes[offset].is_ascii_whitespace()) {
        if bytes[offset] == b'.' {
            dots += 1;
        }
        offset += 1;
    }
    for piece in token[offset..].split('.') {
        let trimmed_start = piece.len() - piece.trim_start().len();
        let name = piece.trim();
        if !name.is_empty() {
            let begin = start + (offset + trimmed_start) as u32;
            segments.push(Segment {
                name: name.to_owned(),
                range: begin..begin + name.len() as u32,
            });
        }
        offset += piece.len() + 1;
    }
    (dots, segments)
}

/// The text of a name node (`identifier`, `concatenated_identifier` pasted together).
pub fn name_text(node: Node<'_>, source: &str) -> String {
    let raw = text(node, source);
    if node.kind() == "concatenated_identifier" {
        raw.replace("##", "").split_whitespace().collect()
    } else {
        raw.to_owned()
    }
}

/// Converts an expression node of the unit's tree.
pub fn convert(node: Node<'_>, source: &str) -> Expr {
    let kind = match node.kind() {
        "number" => ExprKind::Number(number_value(text(node, source))),
        "string" => {
            let raw = text(node, source);
            ExprKind::Str(
                raw.strip_prefix('"')
                    .map(|rest| rest.strip_suffix('"').unwrap_or(rest))
                    .unwrap_or(raw)
                    .to_owned(),
            )
        }
        "identifier" | "concatenated_identifier" => ExprKind::Path {
            dots: 0,
            segments: vec![Segment {
                name: name_text(node, source),
                range: range(node),
            }],
        },
        "path" | "scoped_path" => {
            let (dots, segments) = split_path(text(node, source), node.start_byte() as u32);
            ExprKind::Path { dots, segments }
        }
        "placeholder" => ExprKind::Placeholder(text(node, source).to_owned()),
        "array" => ExprKind::Array(named_children(node).map(|c| convert(c, source)).collect()),
        "parenthesized_expression" => {
            return named_children(node)
                .next()
                .map(|inner| {
                    let mut expr = convert(inner, source);
                    expr.range = range(node);
                    expr
                })
                .unwrap_or(Expr {
                    kind: ExprKind::Invalid,
                    range: range(node),
                });
        }
        "unary_expression" => {
            let op = match fields::OPERATOR.child(node).map(|op| op.kind()) {
                Some("-") => UnaryOp::Neg,
                Some("!") => UnaryOp::Not,
                _ => UnaryOp::Plus,
            };
            ExprKind::Unary(op, Box::new(field(node, &fields::OPERAND, source)))
        }
        "pointer_expression" => ExprKind::Pointer(Box::new(field(node, &fields::OPERAND, source))),
        "transpose_expression" => {
            ExprKind::Transpose(Box::new(field(node, &fields::OPERAND, source)))
        }
        "binary_expression" => {
            let op = match fields::OPERATOR.child(node).map(|op| op.kind()) {
                Some("+") => BinaryOp::Add,
                Some("-") => BinaryOp::Sub,
                Some("*") => BinaryOp::Mul,
                Some("/") => BinaryOp::Div,
                Some("^") => BinaryOp::Pow,
                Some("==") => BinaryOp::Eq,
                Some("!=") => BinaryOp::Ne,
                Some("<") => BinaryOp::Lt,
                Some(">") => BinaryOp::Gt,
                Some("<=") => BinaryOp::Le,
                Some(">=") => BinaryOp::Ge,
                Some("&") | Some("&&") => BinaryOp::And,
                _ => BinaryOp::Or,
            };
            ExprKind::Binary(
                op,
                Box::new(field(node, &fields::LEFT, source)),
                Box::new(field(node, &fields::RIGHT, source)),
            )
        }
        "call_expression" => {
            let callee = field(node, &fields::FUNCTION, source);
            let args = fields::ARGUMENTS
                .child(node)
                .map(|list| named_children(list).map(|c| convert(c, source)).collect())
                .unwrap_or_default();
            ExprKind::Call(Box::new(callee), args)
        }
        "index_expression" => ExprKind::Index(
            Box::new(field(node, &fields::OBJECT, source)),
            Box::new(field(node, &fields::INDEX, source)),
        ),
        "member_expression" => {
            let object = field(node, &fields::OBJECT, source);
            let member_segments = fields::MEMBER
                .child(node)
                .map(|member| match member.kind() {
                    "path" => split_path(text(member, source), member.start_byte() as u32).1,
                    _ => vec![Segment {
                        name: name_text(member, source),
                        range: range(member),
                    }],
                })
                .unwrap_or_default();
            match object.kind {
                // `a .b` (blanks split the path): still one path.
                ExprKind::Path { dots, mut segments } => {
                    segments.extend(member_segments);
                    ExprKind::Path { dots, segments }
                }
                kind => ExprKind::Member(
                    Box::new(Expr {
                        kind,
                        range: object.range,
                    }),
                    member_segments,
                ),
            }
        }
        _ => ExprKind::Invalid,
    };
    Expr {
        kind,
        range: range(node),
    }
}

/// The value of a number literal; `§` marks in it are dropped (a unit's numbers are mostly
/// plain, and are parsed without a copy).
fn number_value(literal: &str) -> f64 {
    let parsed = if literal.contains('§') {
        literal.replace('§', "").parse::<f64>()
    } else {
        literal.parse::<f64>()
    };
    parsed.unwrap_or(f64::NAN)
}

fn field(node: Node<'_>, name: &fields::Field, source: &str) -> Expr {
    name.child(node)
        .map(|child| convert(child, source))
        .unwrap_or(Expr {
            kind: ExprKind::Invalid,
            range: range(node),
        })
}

/// The grammar's fields that the model reads, each with its id looked up once:
/// `Node::child_by_field_name` compares the name with the grammar's field names on every call,
/// a few times per statement of a unit of a hundred thousand statements.
pub(crate) mod fields {
    use std::sync::OnceLock;

    use tree_sitter::Node;

    /// A field of the grammar, by name.
    pub(crate) struct Field {
        name: &'static str,
        id: OnceLock<u16>,
    }

    impl Field {
        const fn new(name: &'static str) -> Field {
            Field {
                name,
                id: OnceLock::new(),
            }
        }

        /// The child of `node` in this field, as `node.child_by_field_name(name)` gives it.
        pub(crate) fn child<'t>(&self, node: Node<'t>) -> Option<Node<'t>> {
            let id = *self.id.get_or_init(|| {
                // A name the grammar does not have is id 0, which no child has, as in
                // `child_by_field_name`.
                anyscript_syntax::parse::language()
                    .field_id_for_name(self.name)
                    .map_or(0, |id| id.get())
            });
            node.child_by_field_id(id)
        }
    }

    /// The `arguments` field.
    pub(crate) static ARGUMENTS: Field = Field::new("arguments");
    /// The `function` field.
    pub(crate) static FUNCTION: Field = Field::new("function");
    /// The `index` field.
    pub(crate) static INDEX: Field = Field::new("index");
    /// The `left` field.
    pub(crate) static LEFT: Field = Field::new("left");
    /// The `macro` field.
    pub(crate) static MACRO: Field = Field::new("macro");
    /// The `member` field.
    pub(crate) static MEMBER: Field = Field::new("member");
    /// The `modifier` field.
    pub(crate) static MODIFIER: Field = Field::new("modifier");
    /// The `name` field.
    pub(crate) static NAME: Field = Field::new("name");
    /// The `object` field.
    pub(crate) static OBJECT: Field = Field::new("object");
    /// The `operand` field.
    pub(crate) static OPERAND: Field = Field::new("operand");
    /// The `operator` field.
    pub(crate) static OPERATOR: Field = Field::new("operator");
    /// The `reference` field.
    pub(crate) static REFERENCE: Field = Field::new("reference");
    /// The `right` field.
    pub(crate) static RIGHT: Field = Field::new("right");
    /// The `type` field.
    pub(crate) static TYPE: Field = Field::new("type");
    /// The `value` field.
    pub(crate) static VALUE: Field = Field::new("value");
}

/// The named children of a node that are not comments or directives.
pub fn named_children<'t>(node: Node<'t>) -> impl Iterator<Item = Node<'t>> {
    let mut cursor = node.walk();
    let children: Vec<Node<'t>> = node
        .named_children(&mut cursor)
        .filter(|child| !child.is_extra())
        .collect();
    children.into_iter()
}

impl Expr {
    /// Calls `visit` on this expression and every expression inside it.
    pub fn walk(&self, visit: &mut impl FnMut(&Expr)) {
        visit(self);
        match &self.kind {
            ExprKind::Array(items) => items.iter().for_each(|item| item.walk(visit)),
            ExprKind::Unary(_, inner)
            | ExprKind::Transpose(inner)
            | ExprKind::Pointer(inner)
            | ExprKind::Member(inner, _) => inner.walk(visit),
            ExprKind::Binary(_, left, right) | ExprKind::Index(left, right) => {
                left.walk(visit);
                right.walk(visit);
            }
            ExprKind::Call(callee, args) => {
                callee.walk(visit);
                args.iter().for_each(|arg| arg.walk(visit));
            }
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_paths_with_dots_and_blanks() {
        let (dots, segments) = split_path("..Segs.UpperArm", 10);
        assert_eq!(dots, 2);
        let names: Vec<_> = segments
            .iter()
            .map(|s| (s.name.as_str(), s.range.clone()))
            .collect();
        assert_eq!(names, [("Segs", 12..16), ("UpperArm", 17..25)]);
        let (dots, segments) = split_path(". Name", 0);
        assert_eq!(
            (dots, segments[0].name.as_str(), segments[0].range.clone()),
            (1, "Name", 2..6)
        );
    }
}
