# Current step for systems/sea_wall.ssd: 0 A until 0.1 s, then 1 A, back to 0 A at 0.6 s.
# Format: see master/src/scenario.rs (override | bias | reset | set).
events:
  - time: 0.1
    variable: motor.current_command
    action: override
    value: 1.0
  - time: 0.6
    variable: motor.current_command
    action: reset
