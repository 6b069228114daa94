//! A persistent elaboration, for the REPL: one top-level scope, the settings, the procedures
//! and the scene kept from one input to the next.
//!
//! Every input (a line, or a block over several lines) is a source of its own (`<repl 3>`),
//! so its diagnostics point into what was typed; its names are bound in the session's scope,
//! where the next input sees them. An input with an error changes nothing: its bindings,
//! procedures, settings and scene declarations are taken back. No "unused" warning is given
//! for a top-level name, since a later input may use it.

use std::collections::HashSet;
use std::path::PathBuf;
use std::rc::Rc;

use nalgebra::Isometry3;

use super::scope::{BindingInfo, Entry as Binding, Env, Frame, Item};
use super::{Ctx, Elaborator, Loader, Mode, Settings};
use crate::diagnostic::Diagnostics;
use crate::lang::mission::{Limits, Mission, Scene};
use crate::lang::syntax;
use crate::lang::value::Value;
use crate::robot::Robot;
use crate::source::{FileId, SourceMap, Span};

/// What a binding made from outside the language is called in messages.
const TAUGHT: &str = "taught point";

/// One input, elaborated.
#[derive(Debug)]
pub struct Entered {
    /// The input's source.
    pub file: FileId,
    /// Its instructions, in the session's scene. Empty when it had an error.
    pub mission: Mission,
    /// What elaboration found.
    pub diagnostics: Diagnostics,
}

/// A persistent elaboration session.
pub struct Session<'a> {
    e: Elaborator<'a>,
    /// The session's own pseudo-file: its top-level scope is the session's scope, and imports
    /// typed at the prompt are relative to the working directory.
    module: FileId,
    settings: Settings,
    /// The number the next input's source is named with.
    next: usize,
    /// The caller's own command words, which a misspelt first word of an input may stand for.
    commands: &'static [&'static str],
    /// What the last accepted input or load changed, to take it back.
    last: Option<Snapshot>,
}

/// What an input may change, to take back when it fails.
struct Snapshot {
    /// Files loaded before: those loaded since are forgotten (a file that failed is read
    /// again next time, not taken from a cache of what failed).
    files: usize,
    names: Frame,
    poisoned: HashSet<String>,
    scene: Scene,
    procs: usize,
    settings: Settings,
}

impl<'a> Session<'a> {
    /// A session with nothing bound; imports and loads are read through `loader`.
    pub fn new(robot: &'a Robot, loader: &'a dyn Loader) -> Session<'a> {
        let mut e = Elaborator::new(robot, loader);
        e.session = true;
        let module = e.add_file(PathBuf::from("<repl>"), "");
        Session {
            e,
            module,
            settings: Settings::default(),
            next: 1,
            last: None,
            commands: &[],
        }
    }

    /// Takes `commands` (the REPL's `jog`, `where`, ...) as words an input may start with, so
    /// that a misspelt first word is also matched against them ("did you mean `jog`?").
    #[must_use]
    pub fn with_commands(mut self, commands: &'static [&'static str]) -> Session<'a> {
        self.commands = commands;
        self
    }

    /// Every source of the session: each input, and every file loaded or imported.
    pub fn sources(&self) -> &SourceMap {
        &self.e.sources
    }

    /// The scene declared so far (by loaded files and inputs).
    pub fn scene(&self) -> &Scene {
        &self.e.mission.scene
    }

    /// The motion settings in effect for the next input.
    pub fn limits(&self) -> Limits {
        self.settings.limits
    }

    /// The `tool` setting in effect for the next input.
    pub fn tool(&self) -> Isometry3<f64> {
        self.settings.tool
    }

    /// Every name bound at the top level, sorted.
    pub fn names(&self) -> Vec<String> {
        let mut names: Vec<String> = self.top().keys().cloned().collect();
        names.sort();
        names
    }

    /// The value a top-level name is bound to (none for a procedure or an unbound name).
    pub fn value(&self, name: &str) -> Option<Value> {
        match &self.top().get(name)?.item {
            Item::Value(v) => Some(v.clone()),
            Item::Proc(_) => None,
        }
    }

    fn top(&self) -> &Frame {
        &self.e.modules[self.module.0 as usize]
    }

    /// Registers a command typed at the prompt (one the language does not parse, such as
    /// `jog x +5`) as a source, so that what it makes can point at it: the span of the whole
    /// text.
    pub fn command(&mut self, text: &str) -> Span {
        let file = self.next_source(text);
        Span::new(file, 0, text.len())
    }

    /// Registers a command-line argument (`arm repl FILE`'s `load FILE`) as a source named
    /// `<command line>`, like [`Session::command`] but outside the numbered inputs.
    pub fn argument(&mut self, text: &str) -> Span {
        let file = self.e.add_file(PathBuf::from("<command line>"), text);
        Span::new(file, 0, text.len())
    }

    /// Numbers the next input `number` (`<repl 7>`), so that the names match what the user
    /// counts (every line typed) rather than only the inputs that make a source. Numbers only
    /// go up.
    pub fn number_next(&mut self, number: usize) {
        self.next = self.next.max(number);
    }

    fn next_source(&mut self, text: &str) -> FileId {
        let name = typed_input(self.next);
        self.next += 1;
        self.e.add_file(PathBuf::from(name), text)
    }

    /// Takes back everything the last accepted input (or load) bound, defined, set or
    /// declared: for an input the language accepts and the arm cannot take (a block declared
    /// while one is held).
    pub fn take_back(&mut self) {
        if let Some(before) = self.last.take() {
            self.restore(before);
        }
    }

    /// Moves block `index` of the scene to `pose` (bottom-face centre), so that what later
    /// inputs compute from it (`top(b)`) is where the block is now, not where it was declared.
    pub fn place_block(&mut self, index: usize, pose: crate::geometry::Pose) {
        if let Some(b) = self.e.mission.scene.blocks.get_mut(index) {
            b.pose = pose;
        }
    }

    /// The value of an expression in the session's scope (`top(b)`, `above(A, 5mm)`), or
    /// `None` if it is not one that evaluates. Binds nothing, reports nothing.
    pub fn value_of(&mut self, text: &str) -> Option<Value> {
        // The same input as the one that did not elaborate as statements: the same name.
        let name = typed_input(self.next.saturating_sub(1).max(1));
        let file = self.e.add_file(PathBuf::from(name), text);
        let expr = syntax::parse_expr(file, text).ok()?;
        let ctx = self.ctx();
        let value = self.e.eval(&expr, &ctx).ok();
        let _ = self.finish_input();
        value.filter(|v| !matches!(v, Value::Unknown))
    }

    /// Marks the top-level names in `names` that are bound to values as taught points (as if
    /// `teach` had bound them), so that teaching them again moves them: for the points of a
    /// file that `save` wrote, loaded again.
    pub fn adopt_as_taught(&mut self, names: &[String]) {
        let module = self.module.0 as usize;
        for name in names {
            let Some(entry) = self.e.modules[module].get(name) else {
                continue;
            };
            if !matches!(entry.item, Item::Value(_)) {
                continue;
            }
            let info = Rc::new(BindingInfo {
                name: name.clone(),
                span: entry.info.span,
                used: std::cell::Cell::new(true),
                warn_unused: false,
                what: TAUGHT,
            });
            let item = entry.item.clone();
            self.e.modules[module].insert(name.clone(), Binding { info, item });
        }
    }

    /// Elaborates one input: statements of the language, as a script's top level holds them.
    pub fn enter(&mut self, text: &str) -> Entered {
        let file = self.next_source(text);
        let parsed = syntax::parse_input(file, text, self.commands);
        let mut diagnostics = Diagnostics::new();
        diagnostics.extend_from(parsed.errors);
        if diagnostics.has_errors() {
            return Entered {
                file,
                mission: self.empty_mission(),
                diagnostics,
            };
        }
        let before = self.snapshot();
        let mut ctx = self.ctx();
        self.e.statements(&parsed.file.statements, &mut ctx);
        self.settings = ctx.settings;
        self.check_new_procs(before.procs);
        let found = self.finish_input();
        diagnostics.extend(found);
        let instructions = std::mem::take(&mut self.e.mission.instructions);
        if diagnostics.has_errors() {
            self.restore(before);
            return Entered {
                file,
                mission: self.empty_mission(),
                diagnostics,
            };
        }
        self.last = Some(before);
        Entered {
            file,
            mission: Mission {
                instructions,
                scene: self.e.mission.scene.clone(),
            },
            diagnostics,
        }
    }

    /// Brings in the names, procedures and scene of the script at `path` (relative to the
    /// working directory), as `load FILE.arm` does: its motions, waits, settings and other
    /// statements that run are left out. `span` is where the path was typed (see
    /// [`Session::command`]). A file with an error brings in nothing.
    pub fn load(&mut self, path: &str, span: Span) -> Diagnostics {
        let before = self.snapshot();
        let mut ctx = self.ctx();
        self.e.import_as(path, span, &mut ctx, Mode::Load);
        self.check_new_procs(before.procs);
        let found = self.finish_input();
        self.e.mission.instructions.clear();
        if found.has_errors() {
            self.restore(before);
        } else {
            self.last = Some(before);
        }
        found
    }

    /// Binds `name` to `value` from outside the language (a taught pose), at `span` (see
    /// [`Session::command`]). A name taught before is taught again; a name bound otherwise, a
    /// keyword or a word that is not a name is refused, in words.
    pub fn bind(&mut self, name: &str, value: Value, span: Span) -> Result<(), String> {
        if !syntax::is_identifier(name) {
            if syntax::is_identifier(&format!("{name}_")) {
                return Err(format!(
                    "`{name}` is a word of the language and cannot name a point: choose another \
                     name"
                ));
            }
            return Err(format!(
                "`{name}` is not a name: use letters, digits and `_`, starting with a letter or \
                 `_`"
            ));
        }
        if super::builtins::is_builtin(name) {
            return Err(format!(
                "`{name}` is a built-in function ({name}(...)): choose another name"
            ));
        }
        if let Some(existing) = self.top().get(name) {
            if existing.info.what != TAUGHT {
                return Err(format!(
                    "`{name}` is already bound (a {}); choose another name",
                    existing.info.what
                ));
            }
        }
        let info = Rc::new(BindingInfo {
            name: name.to_string(),
            span,
            used: std::cell::Cell::new(true),
            warn_unused: false,
            what: TAUGHT,
        });
        let binding = Binding {
            info,
            item: Item::Value(value),
        };
        self.e.modules[self.module.0 as usize].insert(name.to_string(), binding);
        self.e.poisoned[self.module.0 as usize].remove(name);
        Ok(())
    }

    fn ctx(&self) -> Ctx {
        Ctx {
            env: Env::top(self.module),
            settings: self.settings,
            calls: Vec::new(),
            active: Vec::new(),
            mode: Mode::Run,
            dry: false,
        }
    }

    fn empty_mission(&self) -> Mission {
        Mission {
            instructions: Vec::new(),
            scene: self.e.mission.scene.clone(),
        }
    }

    /// Checks, without values, the procedures this input defined and did not call.
    fn check_new_procs(&mut self, from: usize) {
        self.e.check_uncalled_from(from);
    }

    /// The input's diagnostics, and the per-input limits reset for the next one.
    fn finish_input(&mut self) -> Diagnostics {
        self.e.too_large = false;
        self.e.work = 0;
        self.e.fly_pending = None;
        std::mem::take(&mut self.e.diagnostics)
    }

    fn snapshot(&self) -> Snapshot {
        Snapshot {
            files: self.e.sources.len(),
            names: self.top().clone(),
            poisoned: self.e.poisoned[self.module.0 as usize].clone(),
            scene: self.e.mission.scene.clone(),
            procs: self.e.procs.len(),
            settings: self.settings,
        }
    }

    fn restore(&mut self, s: Snapshot) {
        // The files stay in the source map (diagnostics point into them), but no later import
        // or load finds them.
        self.e.identities.retain(|_, id| (id.0 as usize) < s.files);
        self.e.modules[self.module.0 as usize] = s.names;
        self.e.poisoned[self.module.0 as usize] = s.poisoned;
        self.e.mission.scene = s.scene;
        self.e.procs.truncate(s.procs);
        self.settings = s.settings;
    }
}

/// The source name of input `number` typed at a REPL's prompt: `<repl 7>`.
fn typed_input(number: usize) -> String {
    format!("<repl {number}>")
}

/// Whether a source of that name is an input typed at a REPL's prompt (no file).
pub(super) fn is_typed_input(name: &str) -> bool {
    name.starts_with("<repl ") && name.ends_with('>')
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diagnostic::Code;
    use crate::lang::MemoryLoader;
    use crate::lang::mission::InstructionKind;

    fn codes(d: &Diagnostics) -> Vec<Code> {
        d.iter().map(|d| d.code).collect()
    }

    #[test]
    fn a_later_input_sees_the_names_settings_and_procedures_of_earlier_ones() {
        let robot = Robot::zju1();
        let loader = MemoryLoader::new();
        let mut s = Session::new(&robot, &loader);
        for text in [
            "let A = p(250, 0, 200, 180, 0, 0)",
            "speed joint 50%",
            "proc down(P) {\n  moveL P\n}",
        ] {
            let e = s.enter(text);
            assert!(e.diagnostics.iter().next().is_none(), "{text}: {e:?}");
            assert!(e.mission.instructions.is_empty());
        }
        let e = s.enter("moveJ A\ndown(A)");
        assert_eq!(codes(&e.diagnostics), vec![]);
        assert_eq!(e.mission.instructions.len(), 2);
        let InstructionKind::Move(m) = &e.mission.instructions[0].kind else {
            panic!("not a motion: {:?}", e.mission.instructions[0]);
        };
        assert!((m.limits.joint_speed - 0.5).abs() < 1e-12);
        assert_eq!(s.names(), vec!["A".to_string(), "down".to_string()]);
        // Each input is its own source, and spans point into it.
        let span = e.mission.instructions[1].calls[0].span();
        assert_eq!(s.sources().location(span).to_string(), "<repl 4>:2:1");
    }

    #[test]
    fn an_input_with_an_error_changes_nothing() {
        let robot = Robot::zju1();
        let loader = MemoryLoader::new();
        let mut s = Session::new(&robot, &loader);
        let e = s.enter("let A = j(0, 0, 0, 0, 0, 0)\nspeed joint 10%\nmoveJ B");
        assert_eq!(codes(&e.diagnostics), vec![Code::Name]);
        assert!(e.mission.instructions.is_empty());
        assert!(s.names().is_empty());
        assert!((s.limits().joint_speed - 1.0).abs() < 1e-12);
        // Not poisoned either: the name can be bound now, and used.
        let e = s.enter("let A = j(0, 0, 0, 0, 0, 0)");
        assert_eq!(codes(&e.diagnostics), vec![]);
        let e = s.enter("moveJ A");
        assert_eq!(codes(&e.diagnostics), vec![]);
        // A `let` that fails to evaluate does not poison its name for later inputs.
        let e = s.enter("let C = 1mm + 1s");
        assert_eq!(codes(&e.diagnostics), vec![Code::Unit]);
        let e = s.enter("moveJ C");
        assert_eq!(codes(&e.diagnostics), vec![Code::Name]);
    }

    #[test]
    fn top_level_names_are_never_called_unused_but_body_names_are() {
        let robot = Robot::zju1();
        let loader = MemoryLoader::new();
        let mut s = Session::new(&robot, &loader);
        let e = s.enter("let A = 5mm\nmoveJ j(0, 0, 0, 0, 0, 0)");
        assert_eq!(codes(&e.diagnostics), vec![]);
        let e = s.enter("repeat 1 {\n  let unused = 1\n  wait 1ms\n}");
        assert_eq!(codes(&e.diagnostics), vec![Code::Unused]);
    }

    #[test]
    fn a_name_bound_from_outside_is_usable_and_can_be_taught_again() {
        let robot = Robot::zju1();
        let loader = MemoryLoader::new();
        let mut s = Session::new(&robot, &loader);
        let at = s.command("teach A");
        let q = crate::robot::Joints::from([0.1, 0.0, 0.0, 0.0, 0.0, 0.0]);
        assert_eq!(s.bind("A", Value::Joints(q), at), Ok(()));
        assert_eq!(s.bind("A", Value::Joints(q * 2.0), at), Ok(()));
        assert_eq!(s.value("A"), Some(Value::Joints(q * 2.0)));
        let e = s.enter("moveJ A");
        assert_eq!(codes(&e.diagnostics), vec![]);
        let e = s.enter("let B = 1mm");
        assert_eq!(codes(&e.diagnostics), vec![]);
        let refused = s.bind("B", Value::Joints(q), at);
        assert!(refused.is_err_and(|why| why.contains("already bound (a let)")));
        assert!(
            s.bind("moveJ", Value::Joints(q), at)
                .is_err_and(|w| w.contains("a word of"))
        );
        assert!(
            s.bind("top", Value::Joints(q), at)
                .is_err_and(|w| w.contains("built-in"))
        );
        assert!(s.bind("2x", Value::Joints(q), at).is_err());
        // A `let` cannot take a taught name either.
        let e = s.enter("let A = 1mm");
        assert_eq!(codes(&e.diagnostics), vec![Code::Rebind]);
    }

    #[test]
    fn loading_a_script_takes_its_names_procedures_and_scene_but_runs_nothing() {
        let robot = Robot::zju1();
        let script = "table z 0mm\nblock c at p(250, 0, 0, 0, 0, 0) size (30, 30, 30)\n\
                      let A = p(250, 0, 100, 180, 0, 0)\nproc go() {\n  moveJ A\n}\n\
                      speed joint 10%\nmoveJ A\ngo()\nexpect c at p(250, 0, 0, 0, 0, 0)\n";
        let loader = MemoryLoader::new().with("task.arm", script);
        let mut s = Session::new(&robot, &loader);
        let at = s.command("load task.arm");
        let found = s.load("task.arm", at);
        assert_eq!(codes(&found), vec![]);
        assert_eq!(s.names(), vec!["A", "c", "go"]);
        assert_eq!(s.scene().blocks.len(), 1);
        assert!(s.scene().table.is_some());
        assert!((s.limits().joint_speed - 1.0).abs() < 1e-12);
        let e = s.enter("go()");
        assert_eq!(e.mission.instructions.len(), 1);
        assert_eq!(e.mission.scene.blocks.len(), 1);
        // Another script with the same table loads; one with another table does not.
        let loader2 = MemoryLoader::new()
            .with("same.arm", "table z 0mm\nlet S = 1mm\n")
            .with("other.arm", "table z 10mm\n");
        let mut s2 = Session::new(&robot, &loader2);
        let e = s2.enter("table z 0mm");
        assert_eq!(codes(&e.diagnostics), vec![]);
        let at = s2.command("load same.arm");
        assert_eq!(codes(&s2.load("same.arm", at)), vec![]);
        let at = s2.command("load other.arm");
        assert_eq!(codes(&s2.load("other.arm", at)), vec![Code::Scene]);
        // A file that cannot be read is an error at the path typed, and brings in nothing.
        let at = s.command("load missing.arm");
        let found = s.load("missing.arm", at);
        assert_eq!(codes(&found), vec![Code::Import]);
        assert_eq!(s.names(), vec!["A", "c", "go"]);
    }

    #[test]
    fn a_file_that_failed_to_load_is_read_again_and_its_procedures_stay_its_own() {
        let robot = Robot::zju1();
        let bad = "block c at p(250, 0, 0, 0, 0, 0) size (30, 30, 30)\nlet A = 1mm\n\
                   proc go() {\n  log \"bad\"\n}\nlet B = nowhere\n";
        let other = "proc other() {\n  log \"other\"\n}\n";
        let loader = MemoryLoader::new()
            .with("bad.arm", bad)
            .with("other.arm", other);
        let mut s = Session::new(&robot, &loader);
        for text in ["load bad.arm", "load other.arm", "load bad.arm"] {
            let path = text.trim_start_matches("load ");
            let span = s.command(text);
            let found = s.load(path, span);
            assert_eq!(found.has_errors(), path == "bad.arm", "{text}: {found:?}");
        }
        assert_eq!(s.names(), vec!["other"]);
        assert!(s.scene().blocks.is_empty());
        let e = s.enter("go()");
        assert_eq!(codes(&e.diagnostics), vec![Code::Name]);
        let e = s.enter("import \"bad.arm\"");
        assert_eq!(codes(&e.diagnostics), vec![Code::Name]);
        let e = s.enter("import \"bad.arm\"");
        assert_eq!(codes(&e.diagnostics), vec![Code::Name]);
        let e = s.enter("other()");
        let InstructionKind::Log(text) = &e.mission.instructions[0].kind else {
            panic!("{e:?}");
        };
        assert_eq!(text, "other");
    }

    #[test]
    fn taking_back_placing_blocks_values_and_adopting() {
        let robot = Robot::zju1();
        let loader = MemoryLoader::new();
        let mut s = Session::new(&robot, &loader);
        let e = s.enter("block c at p(250, 0, 0, 0, 0, 0) size (30, 30, 30)\nlet A = 2mm");
        assert_eq!(codes(&e.diagnostics), vec![]);
        let e = s.enter("let B = 3mm");
        assert_eq!(codes(&e.diagnostics), vec![]);
        s.take_back();
        assert_eq!(s.names(), vec!["A", "c"]);
        // `top(c)` follows the block where it is put.
        s.place_block(0, crate::geometry::Pose::translation(300.0, 10.0, 0.0));
        let Some(Value::Pose(top)) = s.value_of("top(c)") else {
            panic!("no value");
        };
        assert!((top.translation.vector - nalgebra::Vector3::new(300.0, 10.0, 30.0)).norm() < 1e-9);
        assert_eq!(s.value_of("moveJ A"), None);
        assert_eq!(s.value_of("nowhere"), None);
        // A `let` adopted as taught can be taught again.
        let at = s.command("teach A");
        assert!(s.bind("A", Value::Number(1.0), at).is_err());
        s.adopt_as_taught(&["A".to_string()]);
        assert_eq!(s.bind("A", Value::Number(1.0), at), Ok(()));
    }

    #[test]
    fn a_procedure_typed_with_an_error_in_its_body_is_refused_when_typed() {
        let robot = Robot::zju1();
        let loader = MemoryLoader::new();
        let mut s = Session::new(&robot, &loader);
        let e = s.enter("proc bad() {\n  moveJ nowhere\n}");
        assert_eq!(codes(&e.diagnostics), vec![Code::Name]);
        assert!(s.names().is_empty());
        let e = s.enter("bad()");
        assert_eq!(codes(&e.diagnostics), vec![Code::Name]);
    }
}
