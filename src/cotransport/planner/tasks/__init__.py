"""The tasks of Table I, one module each: a task template and its motion planner.

`cotransport.planner.tasks.base.registered_tasks()` imports the built-in ones
(`BUILTIN`) and any plugin registered under the entry point group `cotransport.tasks`.
"""

BUILTIN = ("search", "displace", "handle", "localize")
#: The tasks a run has when its scenario names none: the paper's three (Table I, Sec. IV).
DEFAULT = ("search", "displace", "handle")
