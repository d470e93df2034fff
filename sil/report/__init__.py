"""The reproduction's report: the paper tables and text (paper), its plots (plots), the navigation
section (nav, plots_nav)."""
