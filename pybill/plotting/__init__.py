"""Plotting: phase portraits and table drawings (matplotlib Figures)."""
from .portrait import mark_joints, portrait, portrait_points
from .table_plot import draw_table, save

__all__ = ["mark_joints", "portrait", "portrait_points", "draw_table", "save"]
