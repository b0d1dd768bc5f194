# Hardware interfaces and their simulated backends (added by the control-loop work).
