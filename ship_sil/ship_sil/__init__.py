"""SIL orchestration for the underactuated-ship autopilot: scenarios, closed loop, isolation."""
