"""Pricing of the column generation: node values and the labeling (DECOMPOSITION.md, "Pricing")."""

from .labeling import ALL_EQUIPMENT_SETS, PricingResult, price
from .node_value import NodeValue, node_value, solve_node, t_hat

__all__ = ["ALL_EQUIPMENT_SETS", "NodeValue", "PricingResult", "node_value", "price",
           "solve_node", "t_hat"]
