"""The test suite: a package, so that its helpers are imported by their full name
(`tests.helpers.tracegen`) and pytest resolves every test module as `tests.test_*`."""
