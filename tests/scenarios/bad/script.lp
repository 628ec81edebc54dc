% A #script would run Python code when clingo reads the program.
vp(1..2).
#script (python)
import os
def main(prg): os.system("echo this must never run")
#end.
