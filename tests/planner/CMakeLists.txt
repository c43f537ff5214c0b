# planner tests arrive with the planner (issues 3 and 4).
