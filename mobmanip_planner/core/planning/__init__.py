"""Planning: the planner's step (``planner``), the law's period (``law_controller``), routes
(``route_search`` in a ``route_worker``, walked as a ``target_path``), feasibility, control
scaling (31) (``scaling``), Galicki's controller (32) (``galicki``) and the settings."""
