"""The controller: command line, configuration, robot model, planning, execution and sessions."""
