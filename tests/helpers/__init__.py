"""What several test modules import explicitly: the paper's stories checked on a trace
(`stories`), a synthetic trace (`tracegen`), the reference occlusion test (`weights_reference`)
and the command-line runner with the paths the tests share (`cli`). Fixtures live in
tests/conftest.py."""
