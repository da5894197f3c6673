//! A bounded undo/redo history of [`Setup`] snapshots. Continuous edits (a slider drag, typing
//! into a field) are coalesced into one step: the app opens a step on the first change and
//! closes it when the gesture ends.

use std::collections::VecDeque;

use epas_core::setup::Setup;

/// Undo/redo stacks of whole-setup snapshots.
#[derive(Debug, Clone)]
pub struct UndoStack {
    undo: VecDeque<Setup>,
    redo: Vec<Setup>,
    limit: usize,
    /// True while a coalesced step is open: further changes join it.
    step_open: bool,
}

impl Default for UndoStack {
    fn default() -> Self {
        Self::new(100)
    }
}

impl UndoStack {
    /// An empty history keeping at most `limit` undo steps.
    pub fn new(limit: usize) -> Self {
        Self {
            undo: VecDeque::new(),
            redo: Vec::new(),
            limit: limit.max(1),
            step_open: false,
        }
    }

    /// Records that the setup changed from `before`. Opens a new step unless one is open.
    pub fn record_change(&mut self, before: &Setup) {
        if self.step_open {
            return;
        }
        self.undo.push_back(before.clone());
        while self.undo.len() > self.limit {
            self.undo.pop_front();
        }
        self.redo.clear();
        self.step_open = true;
    }

    /// Ends the open step (the gesture is over); the next change starts a new one.
    pub fn close_step(&mut self) {
        self.step_open = false;
    }

    /// Restores the setup before the last step; `current` goes onto the redo stack.
    pub fn undo(&mut self, current: &Setup) -> Option<Setup> {
        self.step_open = false;
        let previous = self.undo.pop_back()?;
        self.redo.push(current.clone());
        Some(previous)
    }

    /// Re-applies the last undone step.
    pub fn redo(&mut self, current: &Setup) -> Option<Setup> {
        self.step_open = false;
        let next = self.redo.pop()?;
        self.undo.push_back(current.clone());
        Some(next)
    }

    /// True when there is something to undo.
    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    /// True when there is something to redo.
    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }

    /// Forgets the history (after loading another preset).
    pub fn clear(&mut self) {
        self.undo.clear();
        self.redo.clear();
        self.step_open = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::default_setup;

    fn with_gain(g: f64) -> Setup {
        let mut s = default_setup().expect("embedded preset");
        s.ecu.active_damping.gain = g;
        s
    }

    #[test]
    fn a_drag_is_one_step_and_redo_restores_it() {
        let mut stack = UndoStack::new(10);
        // Three frames of one drag: 1.0 → 1.1 → 1.2 → 1.3
        stack.record_change(&with_gain(1.0));
        stack.record_change(&with_gain(1.1));
        stack.record_change(&with_gain(1.2));
        stack.close_step();
        let current = with_gain(1.3);
        let undone = stack.undo(&current);
        assert_eq!(undone.map(|s| s.ecu.active_damping.gain), Some(1.0));
        assert!(!stack.can_undo());
        let redone = stack.redo(&with_gain(1.0));
        assert_eq!(redone.map(|s| s.ecu.active_damping.gain), Some(1.3));
    }

    #[test]
    fn the_history_is_bounded_and_a_new_edit_clears_redo() {
        let mut stack = UndoStack::new(3);
        for i in 0..5 {
            stack.record_change(&with_gain(i as f64));
            stack.close_step();
        }
        let mut current = with_gain(5.0);
        let mut count = 0;
        while let Some(previous) = stack.undo(&current) {
            current = previous;
            count += 1;
        }
        assert_eq!(count, 3);
        assert!(stack.can_redo());
        stack.record_change(&current);
        assert!(!stack.can_redo());
    }
}
