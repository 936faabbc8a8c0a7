from insertctl.cli import main

main()
