"""The policy node, and the check the apps run before they start it (app_plan)."""
