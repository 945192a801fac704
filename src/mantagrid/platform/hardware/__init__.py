"""The real platform: actuator boards over serial and OptiTrack tracking over NatNet."""
