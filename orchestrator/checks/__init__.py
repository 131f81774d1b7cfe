"""Stage 5, the checks: the pre-flight findings of a scene and the stability limits they grade against
(shared with the watchdog)."""
