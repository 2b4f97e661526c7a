//! The methods of an experiment, by name.

use std::sync::Arc;

use super::{Calibrator, MethodKind};

/// One registered method.
#[derive(Clone)]
pub struct Entry {
    /// Its name in `methods`, thresholds and reports.
    pub name: String,
    /// Where it comes from.
    pub kind: MethodKind,
    /// The method.
    pub method: Arc<dyn Calibrator>,
}

/// Every method of an experiment, in the order they were registered.
#[derive(Clone, Default)]
pub struct Registry {
    entries: Vec<Entry>,
}

impl Registry {
    /// Registers `method` as `name` and returns its index; a name already taken is `None`.
    pub fn register(
        &mut self,
        name: &str,
        kind: MethodKind,
        method: Arc<dyn Calibrator>,
    ) -> Option<usize> {
        if self.find(name).is_some() {
            return None;
        }
        self.entries.push(Entry {
            name: name.into(),
            kind,
            method,
        });
        Some(self.entries.len() - 1)
    }

    /// The index of the method named `name`.
    pub fn find(&self, name: &str) -> Option<usize> {
        self.entries.iter().position(|e| e.name == name)
    }

    /// The method at `index`.
    pub fn get(&self, index: usize) -> &Entry {
        &self.entries[index]
    }

    /// Puts `method` in place of the one at `index`, which keeps its name and kind.
    pub fn replace(&mut self, index: usize, method: Arc<dyn Calibrator>) {
        self.entries[index].method = method;
    }

    /// Every method, in registration order.
    pub fn iter(&self) -> impl Iterator<Item = &Entry> {
        self.entries.iter()
    }
}
