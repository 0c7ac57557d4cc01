"""Names vulture cannot see being used (``vulture assc_verify tests scripts benchmarks tests/vulture_whitelist.py``).

- Result fields of frozen dataclasses: read through ``dataclasses.asdict`` / ``to_dict`` into the JSON outputs.
- The symbolic model's terms that the cross-check evaluates by name (``SymbolicPaperModel.batch("dGdphi", ...)``).
- The parameters of ``__exit__`` that the context-manager protocol passes.
"""

# ruff: noqa: B018, F821

# result fields serialised by dataclasses.asdict / to_dict
_.singular_values  # identify.Identification
_.objective  # envelope.Envelope
_.rotor_reflected  # envelope.Envelope
_.S2zz  # validate
_.S3zz
_.best_slack
_.m3_interval
_.kappa8  # params.PaperParameters: eq. (18)'s friction, read by name in the closed form
_.kappa9
_.kappa10
_.kappa11
_.kappa12
_.kappa13
_.max_rate_difference  # run.EngineCheck
_.wall_fast
_.wall_reference
_.metrics_h  # run.StepStudy
_.metrics_h2
_.worst_dLdt_fuzzy
_.worst_state
_.simulation_unstable_at  # stability.sampled
_.spectral_radius_at_paper_period
_.radius_periods
_.radius_curve
_.equation  # stability.search
_.max_diff_printed
_.max_diff_corrected
_.correct_form
_.task_seconds  # study.sweep.SweepResult
_.newton_iterations  # kinematics.ik.IKSolution
TERMS  # model.checkers: the term names, documented for users

# evaluated by name through SymbolicPaperModel.batch
_.christoffel_C
_.alternative_C
_.dGdphi

# the context-manager protocol
tb

# pytest fixtures, requested by name as test arguments
double_group

# a package's module-level __getattr__ (PEP 562): the lazy names of assc_verify.robots.scorbot
__getattr__

# Evidence fields that the report's sentences and results read by name or through dataclasses.asdict
_.asc_paper
_.assc_scaled
_.asc_scaled
_.asc_max_after
_.sim_last_error
_.wall_s
_.weight_norm

# pytest fixtures requested by name (usefixtures)
toy
fake_plugins

# a hook of the pytest plugin (assc_verify.testing), called by pytest
pytest_addoption

# html.parser.HTMLParser calls it (tests/test_report.py reads index.html with it)
handle_starttag

# selenium.webdriver.ChromeOptions reads it (the browser test names Debian's chromium)
binary_location

# pytest calls it (an autouse fixture of tests/conftest.py)
_own_result_store

# tests/test_docs.py defines it to see the docstring check pass over a private method
_private
