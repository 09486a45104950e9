# Host plugins (issue 7) are added here as they land.
