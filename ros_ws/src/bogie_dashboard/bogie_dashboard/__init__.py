"""The live damage dashboard: a ROS-free library (bounded state, access policy, HTTP/SSE server)
and its ROS shell.

``dashboard_node`` subscribes to the topics and feeds a
:class:`~.state.DashboardState`; a :class:`~.server.DashboardServer` sends its snapshots
to the page in ``assets/`` (plain JavaScript and SVG, nothing loaded from elsewhere).
"""
from .access import DashboardConfigError
from .server import DashboardServer
from .state import DashboardInputError, DashboardState, DiagnosticEntry, FatigueSummary

__all__ = ["DashboardConfigError", "DashboardInputError", "DashboardServer", "DashboardState",
           "DiagnosticEntry", "FatigueSummary"]
