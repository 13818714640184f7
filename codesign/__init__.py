"""codesign: co-design of compliant appendages swimming through resistive media.

Pipeline: Problem (YAML) → Model (CasADi functions) → Simulator | CycleNLP → Result.
"""
__version__ = "0.1.0"
