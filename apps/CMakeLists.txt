# the ir2l command line: thin mains over library code
