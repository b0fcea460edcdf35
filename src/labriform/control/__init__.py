"""Closed-loop control (DESIGN §7.6): a stepped simulation of any number of fish and, behind
the ``control`` extra, Gymnasium environments and baseline controllers."""
