"""Planning: the planner's step (``planner``), routes (``global_layer``), control scaling (31)
(``scaling``) and Galicki's controller (32) (``galicki``)."""
