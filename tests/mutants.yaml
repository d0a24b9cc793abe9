# One-line mutants of the package that scripts/check_mutants.py applies one at a time (issue 9):
# name, what it breaks, the file, the exact old text and its replacement.
- name: env-order
  what: the n_envs transitions of a vector step learned in reverse env order
  path: eqsb3/eq.py
  old: |2
                out,
                phi,
                out_next,
                (buffer_action if buffer_action.ndim == 1 else buffer_action.reshape(-1)).tolist(),
                reward.tolist(),
                discounts,
                float(self.lr_schedule(self._current_progress_remaining)),
                q_cur,
  new: |2
                out[::-1],
                phi[::-1],
                out_next[::-1],
                buffer_action.reshape(-1).tolist()[::-1],
                reward.tolist()[::-1],
                discounts[::-1],
                float(self.lr_schedule(self._current_progress_remaining)),
                None if q_cur is None else q_cur[::-1],
- name: reset-S
  what: the surviving functions' S reset to 0 after a merge
  path: eqsb3/unification.py
  old: 's_new[: len(rest), : len(rest)] = self.S[np.ix_(rest, rest)]'
  new: 's_new[: len(rest), : len(rest)] = 0.0'
- name: min-basis
  what: min_basis off by one (merging down to min_basis - 1)
  path: eqsb3/unification.py
  old: 'if n_basis <= max(self.min_basis, 1):'
  new: 'if n_basis < max(self.min_basis, 1):'
- name: temperature
  what: the callback's own temperature ignored (always the policy's)
  path: eqsb3/unification.py
  old: return self.model.policy.temperature if self.temperature is None else self.temperature
  new: return self.model.policy.temperature
- name: merge-normalize
  what: normalize_output not passed to the merge
  path: eqsb3/unification.py
  old: self.weight_rule, policy.normalize_output
  new: self.weight_rule
- name: lr-frozen
  what: the learning-rate schedule frozen at its start
  path: eqsb3/eq.py
  old: float(self.lr_schedule(self._current_progress_remaining)),
  new: float(self.lr_schedule(1.0)),
- name: eq21-outer
  what: eq. 21 with outer(dx, dx) instead of diag(dx^2)
  path: eqsb3/basis.py
  old: sigma_new = sigma_n + np.diag(dx**2)
  new: sigma_new = sigma_n + np.outer(dx, dx)
- name: policy-params
  what: RBFPolicy's saved constructor parameters without normalize_output
  path: eqsb3/policies.py
  old: |2
                normalize_output=self.normalize_output,
                initial_value=self.initial_value,
  new: |2
                initial_value=self.initial_value,
- name: temperature-stale
  what: a T schedule read before the step's progress update (every draw one step behind)
  path: eqsb3/eq.py
  old: |2
                self._update_current_progress_remaining(self.num_timesteps, self._total_timesteps)
                if temperature is not None:
                    self.policy.temperature = temperature(self._current_progress_remaining)
  new: |2
                if temperature is not None:
                    self.policy.temperature = temperature(self._current_progress_remaining)
                self._update_current_progress_remaining(self.num_timesteps, self._total_timesteps)
- name: temperature-load
  what: a loaded model's T schedule restarted at its start, not at the saved progress
  path: eqsb3/eq.py
  old: "        return self._temperature_schedule(self._current_progress_remaining)"
  new: "        return self._temperature_schedule(1.0)"
