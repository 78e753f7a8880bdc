"""The built-in tasks of Table I; importing this package registers them."""

from cotransport.planner.tasks import displace, handle, search  # noqa: F401
