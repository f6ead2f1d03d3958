"""The fireswarm Flower app: its two components, from the installed fireswarm package."""
