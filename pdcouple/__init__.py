"""pdcouple: orchestration of the symbolic and numeric layers (CLI, cases, scenes, studies)."""
