//! The typed syntax tree: what a script says, with the span of every node.
//!
//! Built from pest's parse by `syntax::lower`; nothing outside `syntax` sees pest types. Spans
//! compare equal whatever their position, so trees compare by meaning.

use super::units::Unit;
use crate::source::Span;

/// A name as written, with where.
#[derive(Clone, Debug, PartialEq)]
pub struct Ident {
    /// The name.
    pub name: String,
    /// Where it is written.
    pub span: Span,
}

/// One parsed file.
#[derive(Clone, Debug, PartialEq)]
pub struct File {
    /// Top-level statements in order.
    pub statements: Vec<Stmt>,
}

/// A `{ ... }` body.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Its statements in order.
    pub statements: Vec<Stmt>,
    /// From `{` to `}`.
    pub span: Span,
}

/// A statement and its span (the whole line, or lines for a body).
#[derive(Clone, Debug, PartialEq)]
pub struct Stmt {
    /// What it says.
    pub kind: StmtKind,
    /// Where.
    pub span: Span,
}

/// Every kind of statement.
#[derive(Clone, Debug, PartialEq)]
#[allow(clippy::large_enum_variant)] // motions are the common statement; boxing them saves nothing
pub enum StmtKind {
    /// `import "file.arm"`.
    Import {
        /// The path as written.
        path: String,
        /// The string's span.
        path_span: Span,
    },
    /// `let name = value`.
    Let {
        /// The bound name.
        name: Ident,
        /// Its value.
        value: Expr,
    },
    /// `proc name(params) { body }`.
    Proc {
        /// The procedure's name.
        name: Ident,
        /// Parameter names.
        params: Vec<Ident>,
        /// What it does.
        body: Body,
    },
    /// `repeat N { body }`.
    Repeat {
        /// How many times.
        count: Expr,
        /// What is repeated.
        body: Body,
    },
    /// `for i in A..B { body }`.
    For {
        /// The loop variable.
        var: Ident,
        /// First value.
        start: Expr,
        /// One past the last value.
        end: Expr,
        /// What is repeated.
        body: Body,
    },
    /// `moveJ`, `moveL` or `home` with options.
    Motion(MotionStmt),
    /// `suction on` / `suction off`.
    Suction {
        /// On or off.
        on: bool,
    },
    /// `wait D`.
    Wait {
        /// How long.
        duration: Expr,
    },
    /// `log "text"`.
    Log {
        /// The text.
        text: String,
    },
    /// `speed joint 80%`, `tool p(...)`, ...
    Setting(Setting),
    /// `table z 0mm`.
    Table {
        /// Height of the table surface.
        z: Expr,
    },
    /// `obstacle name box (centre) size (extents)`.
    Obstacle {
        /// Its name.
        name: Ident,
        /// Centre of the box, base frame.
        centre: Triple,
        /// Full extents along x, y, z.
        size: Triple,
    },
    /// `block name at POSE size (extents)`.
    Block {
        /// Its name.
        name: Ident,
        /// Pose of the bottom-face centre.
        at: Expr,
        /// Full extents along its x, y, z.
        size: Triple,
    },
    /// `expect A on B` / `expect A at POSE [within ...]`.
    Expect {
        /// The block the expectation is about.
        block: Ident,
        /// Where it should be.
        place: ExpectPlace,
        /// `within` tolerances, as written.
        within: Vec<Expr>,
    },
    /// `name(args)`: a procedure call.
    Call(Call),
}

/// Where an `expect` wants its block.
#[derive(Clone, Debug, PartialEq)]
pub enum ExpectPlace {
    /// Resting on another block.
    On(Ident),
    /// At a pose.
    At(Expr),
}

/// `(a, b, c)` in scene statements.
#[derive(Clone, Debug, PartialEq)]
pub struct Triple {
    /// The three values.
    pub items: [Expr; 3],
    /// From `(` to `)`.
    pub span: Span,
}

/// `moveJ`, `moveL` or `home`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MotionKeyword {
    /// Joint-space move.
    Joint,
    /// Straight tool line.
    Linear,
    /// `home`: a joint move to the zero position.
    Home,
}

/// A motion statement.
#[derive(Clone, Debug, PartialEq)]
pub struct MotionStmt {
    /// Which motion.
    pub kind: MotionKeyword,
    /// The keyword's span.
    pub keyword: Span,
    /// The target (none for `home`).
    pub target: Option<Expr>,
    /// Options in the order written.
    pub options: Vec<MotionOption>,
}

/// One motion option and its span.
#[derive(Clone, Debug, PartialEq)]
pub struct MotionOption {
    /// Which option.
    pub kind: OptionKind,
    /// From the keyword to the end of its value.
    pub span: Span,
}

/// The motion options.
#[derive(Clone, Debug, PartialEq)]
pub enum OptionKind {
    /// `via P1, P2`.
    Via(Vec<Expr>),
    /// `speed X`.
    Speed(Expr),
    /// `accel X`.
    Accel(Expr),
    /// `in D`.
    In(Expr),
    /// `conf(shoulder, elbow, wrist)`.
    Conf([Ident; 3]),
    /// `fly`.
    Fly,
}

impl OptionKind {
    /// The option's keyword.
    pub fn keyword(&self) -> &'static str {
        match self {
            OptionKind::Via(_) => "via",
            OptionKind::Speed(_) => "speed",
            OptionKind::Accel(_) => "accel",
            OptionKind::In(_) => "in",
            OptionKind::Conf(_) => "conf",
            OptionKind::Fly => "fly",
        }
    }
}

/// `joint` or `linear` in a setting.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    /// Joint space.
    Joint,
    /// Cartesian (tool line).
    Linear,
}

/// A setting statement.
#[derive(Clone, Debug, PartialEq)]
pub enum Setting {
    /// `speed joint|linear X`.
    Speed(Axis, Expr),
    /// `accel joint|linear X`.
    Accel(Axis, Expr),
    /// `jerk joint X`.
    Jerk(Axis, Expr),
    /// `tool POSE`.
    Tool(Expr),
}

/// An expression and its span.
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    /// What it computes.
    pub kind: ExprKind,
    /// Where.
    pub span: Span,
}

/// Expression forms.
#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    /// A bare number.
    Number(f64),
    /// A number with a unit, as written (`2.5cm` is `Quantity(2.5, Cm)`).
    Quantity(f64, Unit),
    /// `pi`: the angle 180 deg.
    Pi,
    /// A name.
    Name(Ident),
    /// `-x`.
    Neg(Box<Expr>),
    /// `a + b`, `a * b`, ...
    Binary(BinOp, Box<Expr>, Box<Expr>),
    /// `f(args)`.
    Call(Call),
    /// `"text"`.
    Text(String),
}

/// Binary operators.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    /// `+`.
    Add,
    /// `-`.
    Sub,
    /// `*`.
    Mul,
    /// `/`.
    Div,
}

impl BinOp {
    /// The operator as written.
    pub fn symbol(self) -> &'static str {
        match self {
            BinOp::Add => "+",
            BinOp::Sub => "-",
            BinOp::Mul => "*",
            BinOp::Div => "/",
        }
    }
}

/// A call: `name(args)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Call {
    /// The function or procedure.
    pub name: Ident,
    /// Arguments in order.
    pub args: Vec<Expr>,
    /// From the name to `)`.
    pub span: Span,
}
