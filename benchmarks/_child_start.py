"""The first lines of the benchmarks' child scripts that cycle FMU instances
(exit_status.py's --cycles, memory_per_instance.py): their text is put in front of each
child script's own (``(HERE / "_child_start.py").read_text()``), so that both start an
instance the same way.  No side effects: tests/test_fmu_exit.py loads both benchmarks
in the test process."""


def start(s, fmi3=False):
    """Instantiate the FMU2Slave (FMI 2.0: setupExperiment(0)) or FMU3Slave ``s`` and
    initialise it with its default start values."""
    if fmi3:
        s.instantiate(logMessage=lambda *a: None)
        s.enterInitializationMode(startTime=0.0)
    else:
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
    s.exitInitializationMode()
