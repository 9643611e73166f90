//! A native co-simulation master: the FMU models coupled in Rust, without the C API.
//!
//! It connects every output of one unit to the input of the same name of another (the
//! interface contract of docs/interface.md), plus explicit connections, and steps the units
//! with a fixed communication step, Gauss-Seidel in the given order. The calibration of the
//! mission manager, the benchmarks and the Rust integration tests drive the models with it;
//! users drive the FMUs with the Python runner (`python/quadsim/runner.py`), which follows
//! the same rules.

use fmi2_export::model::{
    Environment, Log, LogEntry, Model, VarType, VariableAccess, VariableInfo,
};

/// A value of any FMI type, for setting parameters by name.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

impl From<f64> for Value {
    fn from(x: f64) -> Self {
        Value::Real(x)
    }
}
impl From<i32> for Value {
    fn from(x: i32) -> Self {
        Value::Integer(x)
    }
}
impl From<bool> for Value {
    fn from(x: bool) -> Self {
        Value::Boolean(x)
    }
}
impl From<&str> for Value {
    fn from(x: &str) -> Self {
        Value::String(x.to_owned())
    }
}

/// One model instance as the master sees it.
pub trait Unit {
    fn name(&self) -> &str;
    fn variables(&self) -> &'static [VariableInfo];
    fn get(&self, v: &VariableInfo) -> Value;
    fn set(&mut self, v: &VariableInfo, value: &Value) -> Result<(), String>;
    fn initialize(&mut self, start_time: f64) -> Result<(), String>;
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), String>;
    /// Messages the model logged since the last call.
    fn take_log(&mut self) -> Vec<LogEntry>;
}

/// A [`Model`] with its log, as a [`Unit`].
pub struct ModelUnit<M: Model> {
    pub name: String,
    pub model: M,
    log: Log,
    initialized: bool,
    /// A (tunable) parameter was set after initialization: the model hears of it before
    /// the next step, as through the FFI layer.
    parameters_changed: bool,
}

impl<M: Model> ModelUnit<M> {
    pub fn new(name: &str, env: &Environment) -> Self {
        ModelUnit {
            name: name.to_owned(),
            model: M::new(env),
            log: Log::default(),
            initialized: false,
            parameters_changed: false,
        }
    }
}

impl<M: Model> Unit for ModelUnit<M> {
    fn name(&self) -> &str {
        &self.name
    }
    fn variables(&self) -> &'static [VariableInfo] {
        M::Vars::variables()
    }
    fn get(&self, v: &VariableInfo) -> Value {
        let vars = self.model.vars();
        let r = v.value_reference;
        match v.ty {
            VarType::Real => Value::Real(vars.get_real(r).expect("from the table")),
            VarType::Integer => Value::Integer(vars.get_integer(r).expect("from the table")),
            VarType::Boolean => Value::Boolean(vars.get_boolean(r).expect("from the table")),
            VarType::String => Value::String(vars.get_string(r).expect("from the table").into()),
        }
    }
    fn set(&mut self, v: &VariableInfo, value: &Value) -> Result<(), String> {
        if self.initialized && v.causality == fmi2_export::model::Causality::Parameter {
            if v.variability != fmi2_export::model::Variability::Tunable {
                return Err(format!(
                    "{}.{} is a fixed parameter: set it before initialization",
                    self.name, v.name
                ));
            }
            self.parameters_changed = true;
        }
        let vars = self.model.vars_mut();
        let r = v.value_reference;
        let ok = match (v.ty, value) {
            (VarType::Real, Value::Real(x)) => vars.set_real(r, *x),
            (VarType::Integer, Value::Integer(x)) => vars.set_integer(r, *x),
            (VarType::Boolean, Value::Boolean(x)) => vars.set_boolean(r, *x),
            (VarType::String, Value::String(x)) => vars.set_string(r, x),
            (t, val) => {
                return Err(format!(
                    "{}.{}: a {t:?} cannot take {val:?}",
                    self.name, v.name
                ))
            }
        };
        debug_assert!(ok);
        Ok(())
    }
    fn initialize(&mut self, start_time: f64) -> Result<(), String> {
        self.model
            .initialize(start_time, &mut self.log)
            .map_err(|e| format!("{}: initialization: {e}", self.name))?;
        self.initialized = true;
        Ok(())
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        if self.parameters_changed {
            self.model
                .parameters_changed(&mut self.log)
                .map_err(|e| format!("{}: applying changed parameters: {e}", self.name))?;
            self.parameters_changed = false;
        }
        self.model
            .do_step(t, h, &mut self.log)
            .map_err(|e| format!("{}: step at t = {t}: {e}", self.name))
    }
    fn take_log(&mut self) -> Vec<LogEntry> {
        self.log.drain().collect()
    }
}

/// A value moved from an output of one unit to an input of another.
#[derive(Debug, Clone, Copy)]
struct Link {
    src: usize,
    src_var: &'static VariableInfo,
    dst: usize,
    dst_var: &'static VariableInfo,
}

/// Coupled units stepped Gauss-Seidel in the order they were added.
pub struct Master {
    units: Vec<Box<dyn Unit>>,
    links: Vec<Link>,
    pub time: f64,
    initialized: bool,
}

impl Default for Master {
    fn default() -> Self {
        Self::new()
    }
}

impl Master {
    pub fn new() -> Self {
        Master {
            units: Vec::new(),
            links: Vec::new(),
            time: 0.0,
            initialized: false,
        }
    }

    /// Adds a unit; units step in the order they are added.
    pub fn add(&mut self, unit: Box<dyn Unit>) -> usize {
        self.units.push(unit);
        self.units.len() - 1
    }

    fn index(&self, unit: &str) -> Result<usize, String> {
        self.units
            .iter()
            .position(|u| u.name() == unit)
            .ok_or_else(|| format!("no unit named '{unit}'"))
    }

    fn var(&self, unit: usize, name: &str) -> Result<&'static VariableInfo, String> {
        self.units[unit]
            .variables()
            .iter()
            .find(|v| v.name == name)
            .ok_or_else(|| format!("{} has no variable '{name}'", self.units[unit].name()))
    }

    /// Sets a variable (a parameter before [`Master::initialize`], or an input).
    pub fn set(&mut self, unit: &str, name: &str, value: impl Into<Value>) -> Result<(), String> {
        let u = self.index(unit)?;
        let v = self.var(u, name)?;
        self.units[u].set(v, &value.into())
    }

    pub fn get(&self, unit: &str, name: &str) -> Result<Value, String> {
        let u = self.index(unit)?;
        let v = self.var(u, name)?;
        Ok(self.units[u].get(v))
    }

    /// A Real variable's value.
    pub fn real(&self, unit: &str, name: &str) -> Result<f64, String> {
        match self.get(unit, name)? {
            Value::Real(x) => Ok(x),
            other => Err(format!("{unit}.{name} is not a Real: {other:?}")),
        }
    }

    /// Connects `src.out` to `dst.inp` explicitly.
    pub fn connect(&mut self, src: &str, out: &str, dst: &str, inp: &str) -> Result<(), String> {
        let (s, d) = (self.index(src)?, self.index(dst)?);
        let (sv, dv) = (self.var(s, out)?, self.var(d, inp)?);
        if sv.ty != dv.ty {
            return Err(format!("{src}.{out} and {dst}.{inp} have different types"));
        }
        if self
            .links
            .iter()
            .any(|l| l.dst == d && l.dst_var.name == inp)
        {
            return Err(format!("{dst}.{inp} is already connected"));
        }
        self.links.push(Link {
            src: s,
            src_var: sv,
            dst: d,
            dst_var: dv,
        });
        Ok(())
    }

    /// Connects every output to every input of another unit with the same name.
    pub fn connect_equal_names(&mut self) -> Result<(), String> {
        let mut pairs = Vec::new();
        for (s, su) in self.units.iter().enumerate() {
            for (d, du) in self.units.iter().enumerate() {
                if s == d {
                    continue;
                }
                for sv in su
                    .variables()
                    .iter()
                    .filter(|v| v.causality == fmi2_export::model::Causality::Output)
                {
                    if let Some(dv) = du.variables().iter().find(|v| {
                        v.causality == fmi2_export::model::Causality::Input && v.name == sv.name
                    }) {
                        pairs.push((su.name().to_owned(), sv.name, du.name().to_owned(), dv.name));
                    }
                }
            }
        }
        for (s, sv, d, dv) in pairs {
            self.connect(&s, sv, &d, dv)?;
        }
        Ok(())
    }

    fn move_into(&mut self, dst: usize) -> Result<(), String> {
        for i in 0..self.links.len() {
            let l = self.links[i];
            if l.dst == dst {
                let x = self.units[l.src].get(l.src_var);
                self.units[l.dst].set(l.dst_var, &x)?;
            }
        }
        Ok(())
    }

    /// Initializes every unit, then hands the initial outputs to the inputs.
    pub fn initialize(&mut self, start_time: f64) -> Result<(), String> {
        for u in &mut self.units {
            u.initialize(start_time)?;
        }
        for d in 0..self.units.len() {
            self.move_into(d)?;
        }
        self.time = start_time;
        self.initialized = true;
        Ok(())
    }

    /// One communication step of every unit, Gauss-Seidel.
    pub fn step(&mut self, h: f64) -> Result<(), String> {
        if !self.initialized {
            return Err("Master::step before Master::initialize".into());
        }
        for d in 0..self.units.len() {
            self.move_into(d)?;
            self.units[d].do_step(self.time, h)?;
        }
        self.time += h;
        Ok(())
    }

    /// Everything the units logged since the last call, with the unit's name.
    pub fn take_log(&mut self) -> Vec<(String, LogEntry)> {
        let mut out = Vec::new();
        for u in &mut self.units {
            let n = u.name().to_owned();
            out.extend(u.take_log().into_iter().map(|e| (n.clone(), e)));
        }
        out
    }
}
