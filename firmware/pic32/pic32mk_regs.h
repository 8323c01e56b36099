/**
 * @file pic32mk_regs.h
 * @brief The PIC32MK1024MCM100 registers, bits, interrupt vectors and configuration words the WNC
 *        board port uses (no XC32 headers here: we build with Debian's freestanding
 *        mipsel-linux-gnu-gcc).
 *
 * Part: PIC32MK1024MCM100 (family "PIC32MK GPK/MCM with CAN FD", datasheet DS60001519; 100 pins,
 * 1 MB program flash, 256 KB RAM, MIPS32 microAptiv MPU core with FPU at up to 120 MHz, four CAN FD
 * modules). Chosen because the GP/MC parts (…GPE100, …MCF100) have CAN 2.0B, not CAN FD.
 *
 * A flat table of literals, named as Microchip's device header names them, so that it diffs line
 * by line against the vendor values:
 *   PIC32_<REG>            register address          (p32mk1024mcm100.h `address(...)`)
 *   PIC32_<REG>_<FIELD>    field mask                (p32mk1024mcm100.h `_<REG>_<FIELD>_MASK`)
 *   PIC32_<REG>_<FIELD>_POS field position           (`_<REG>_<FIELD>_POSITION`)
 *   PIC32_VEC_<NAME>       interrupt vector number   (`_<NAME>_VECTOR`)
 *   PIC32_DEVCFGn_<FIELD>[_<SETTING>]  configuration-word field mask / setting value
 *                                                    (configuration.data CSETTING / CVALUE)
 * tests/firmware/test_pic32_vendor.py checks every one of these against the vendor facts in
 * tests/firmware/data/pic32mk1024mcm100_dfp.txt (PIC32MK-MC_DFP 1.11.151, source named there) and
 * fails on any mismatch; the few constants that are not in the vendor files (MIPS32 architecture,
 * datasheet keys and mode codes, PPS pin codes, derived clocks) are listed there with the reason.
 */
#ifndef PIC32MK_REGS_H
#define PIC32MK_REGS_H

#include <stdint.h>

/** Register at kseg1 (uncached) address `a` (a host unit test may substitute its own). */
#ifndef PIC32_REG
#define PIC32_REG(a) (*(volatile uint32_t *)(uintptr_t)(a))
#endif
#ifndef PIC32_REG16
#define PIC32_REG16(a) (*(volatile uint16_t *)(uintptr_t)(a))
#endif
/* Atomic shadows of most SFRs: CLR/SET/INV at +4/+8/+C (the header declares them there). */
#ifndef PIC32_CLR
#define PIC32_CLR(a) PIC32_REG((a) + 0x4u)
#define PIC32_SET(a) PIC32_REG((a) + 0x8u)
#define PIC32_INV(a) PIC32_REG((a) + 0xCu)
#endif

/* kseg0/kseg1 virtual address -> physical (DMA and CAN message RAM take physical addresses). */
#define PIC32_KVA_TO_PA(v) ((uint32_t)(uintptr_t)(v) & 0x1FFFFFFFu)
#define PIC32_PA_TO_KVA1(p) ((uint32_t)(p) | 0xA0000000u)
/** CAN FD message object at the physical address `ua` of a CiFIFOUAm register (uncached). */
#ifndef PIC32_CAN_OBJ
#define PIC32_CAN_OBJ(ua) ((volatile uint32_t *)(uintptr_t)PIC32_PA_TO_KVA1(ua))
#endif

/* --- Memory map (DS60001519 §4, Figure 4-1); the linker script and the image test repeat it -- */
#define PIC32_PFLASH_KSEG0 0x9D000000u /* program flash, 1 MB (physical 0x1D000000) */
#define PIC32_PFLASH_SIZE 0x00100000u
#define PIC32_BOOT_KSEG1 0xBFC00000u /* lower boot alias, reset vector (physical 0x1FC00000) */
#define PIC32_RAM_KSEG0 0x80000000u  /* data RAM, 256 KB (physical 0x00000000) */
#define PIC32_RAM_SIZE 0x00040000u

/* --- Clocks (set by the configuration words below) ------------------------------------------ */
#define PIC32_SYSCLK_HZ 120000000ul /* SPLL: FRC 8 MHz / FPLLIDIV 1 * FPLLMULT 60 / FPLLODIV 4 */
#define PIC32_CORE_TIMER_HZ (PIC32_SYSCLK_HZ / 2ul) /* MIPS32: CP0 Count runs at SYSCLK/2 */
#define PIC32_PBCLK2_HZ (PIC32_SYSCLK_HZ / 2ul)     /* PB2DIV.PBDIV reset value: /2 (UART) */
#define PIC32_PBCLK3_HZ (PIC32_SYSCLK_HZ / 2ul)     /* PB3DIV.PBDIV reset value: /2 (timers) */
/* CAN FD module clock: SYSCLK, as in Microchip's CAN FD examples for this part (CFD1CON.CLKSEL0
 * left at its reset value 0). Needs silicon: what CLKSEL0 = 1 selects is not in the DFP header. */
#define PIC32_CAN_CLK_HZ PIC32_SYSCLK_HZ

/* --- CP0 registers (MIPS32 PRA: register number, select) ------------------------------------ */
#define CP0_COUNT "$9, 0"
#define CP0_COMPARE "$11, 0"
#define CP0_STATUS "$12, 0"
#define CP0_INTCTL "$12, 1"
#define CP0_CAUSE "$13, 0"
#define CP0_EBASE "$15, 1"
#define CP0_STATUS_IE 0x00000001u

/* --- System configuration, oscillator, watchdog --------------------------------------------- */
#define PIC32_CFGCON 0xBF800000u
#define PIC32_CFGCON_IOLOCK 0x00002000u /* PPS lock */
#define PIC32_SYSKEY 0xBF800030u
#define PIC32_SYSKEY_UNLOCK1 0xAA996655u /* DS60001519 §6: write 0, key 1, key 2; lock: 0 */
#define PIC32_SYSKEY_UNLOCK2 0x556699AAu
#define PIC32_WDTCON 0xBF800C00u
#define PIC32_WDTCON_ON 0x00008000u
#define PIC32_WDTCON_WDTCLRKEY 0xFFFF0000u
#define PIC32_WDTCON_WDTCLRKEY_POS 16u
#define PIC32_WDT_CLEAR_KEY 0x5743u /* DS60001519 §25: 16-bit write of this key to WDTCLRKEY */
#define PIC32_OSCCON 0xBF801200u
#define PIC32_OSCCON_SLPEN 0x00000010u /* 0: WAIT enters Idle (clocks run), 1: Sleep */

/* --- Interrupt controller (EVIC): single-vector mode, priority 1 for every source ----------- */
#define PIC32_INTCON 0xBF810000u
#define PIC32_INTCON_MVEC 0x00001000u
#define PIC32_IFS0 0xBF810040u
#define PIC32_IFS5 0xBF810090u
#define PIC32_IEC0 0xBF8100C0u
#define PIC32_IEC5 0xBF810110u
#define PIC32_IPC0 0xBF810140u
#define PIC32_IPC41 0xBF8103D0u
#define PIC32_OFF000 0xBF810540u
#define PIC32_OFF165 0xBF8107D4u
#define PIC32_OFF166 0xBF8107D8u
#define PIC32_OFF167 0xBF8107DCu
/* core timer */
#define PIC32_VEC_CORE_TIMER 0u
#define PIC32_IFS0_CTIF 0x00000001u
#define PIC32_IEC0_CTIE 0x00000001u
#define PIC32_IPC0_CTIS 0x00000003u
#define PIC32_IPC0_CTIP 0x0000001Cu
#define PIC32_IPC0_CTIP_POS 2u
/* UART6 receive / transmit (the radio) */
#define PIC32_VEC_UART6_RX 165u
#define PIC32_IFS5_U6RXIF 0x00000020u
#define PIC32_IEC5_U6RXIE 0x00000020u
#define PIC32_IPC41_U6RXIS 0x00000300u
#define PIC32_IPC41_U6RXIP 0x00001C00u
#define PIC32_IPC41_U6RXIP_POS 10u
#define PIC32_VEC_UART6_TX 166u
#define PIC32_IFS5_U6TXIF 0x00000040u
#define PIC32_IEC5_U6TXIE 0x00000040u
#define PIC32_IPC41_U6TXIS 0x00030000u
#define PIC32_IPC41_U6TXIP 0x001C0000u
#define PIC32_IPC41_U6TXIP_POS 18u
/* CAN FD 1, all events (the bench link) */
#define PIC32_VEC_CAN1 167u
#define PIC32_IFS5_CAN1IF 0x00000080u
#define PIC32_IEC5_CAN1IE 0x00000080u
#define PIC32_IPC41_CAN1IS 0x03000000u
#define PIC32_IPC41_CAN1IP 0x1C000000u
#define PIC32_IPC41_CAN1IP_POS 26u

/* --- UART6: radio, on the board's USB-UART bridge ------------------------------------------- */
#define PIC32_U6MODE 0xBF848A00u
#define PIC32_U6STA 0xBF848A10u
#define PIC32_U6TXREG 0xBF848A20u
#define PIC32_U6RXREG 0xBF848A30u
#define PIC32_U6BRG 0xBF848A40u
#define PIC32_U6MODE_BRGH 0x00000008u /* PDSEL = 0, STSEL = 0: 8N1; CLKSEL = 0 (reset) */
#define PIC32_U6MODE_ON 0x00008000u
#define PIC32_U6STA_URXDA 0x00000001u
#define PIC32_U6STA_OERR 0x00000002u
#define PIC32_U6STA_UTXBF 0x00000200u
#define PIC32_U6STA_UTXEN 0x00000400u
#define PIC32_U6STA_URXEN 0x00001000u /* URXISEL = 0: RX irq while data; UTXISEL = 0: TX irq
                                       * while the FIFO has room */
#define PIC32_U6BRG_BRG 0x000FFFFFu

/* --- CAN FD 1 (register layout of the MCP2517FD map) --------------------------------------- */
#define PIC32_CFD1CON 0xBF880000u
#define PIC32_CFD1NBTCFG 0xBF880010u
#define PIC32_CFD1INT 0xBF880070u
#define PIC32_CFD1FIFOBA 0xBF880130u
#define PIC32_CFD1FIFOCON1 0xBF880170u /* FIFO 1: transmit */
#define PIC32_CFD1FIFOSTA1 0xBF880180u
#define PIC32_CFD1FIFOUA1 0xBF880190u
#define PIC32_CFD1FIFOCON2 0xBF8801A0u /* FIFO 2: receive */
#define PIC32_CFD1FIFOSTA2 0xBF8801B0u
#define PIC32_CFD1FIFOUA2 0xBF8801C0u
#define PIC32_CFD1FLTCON0 0xBF880740u
#define PIC32_CFD1FLTOBJ0 0xBF8807C0u
#define PIC32_CFD1MASK0 0xBF8807D0u
#define PIC32_CFD1CON_CLKSEL0 0x00000080u
#define PIC32_CFD1CON_ON 0x00008000u
#define PIC32_CFD1CON_STEF 0x00080000u
#define PIC32_CFD1CON_TXQEN 0x00100000u
#define PIC32_CFD1CON_OPMOD 0x00E00000u
#define PIC32_CFD1CON_OPMOD_POS 21u
#define PIC32_CFD1CON_REQOP 0x07000000u
#define PIC32_CFD1CON_REQOP_POS 24u
#define PIC32_CFD_MODE_CONFIG 4u  /* OPMOD/REQOP codes (DS60001519 §24, MCP2517FD CiCON) */
#define PIC32_CFD_MODE_CLASSIC 6u /* normal CAN 2.0 mode: bench frames carry <= 8 bytes */
#define PIC32_CFD1NBTCFG_SJW_POS 0u
#define PIC32_CFD1NBTCFG_TSEG2_POS 8u
#define PIC32_CFD1NBTCFG_TSEG1_POS 16u
#define PIC32_CFD1NBTCFG_BRP_POS 24u
#define PIC32_CFD1INT_RXIE 0x00020000u
#define PIC32_CFD1FIFOCON1_TXEN 0x00000080u
#define PIC32_CFD1FIFOCON1_UINC 0x00000100u
#define PIC32_CFD1FIFOCON1_TXREQ 0x00000200u
#define PIC32_CFD1FIFOCON1_FSIZE_POS 24u  /* depth - 1 */
#define PIC32_CFD1FIFOCON1_PLSIZE_POS 29u /* 0 = 8 payload bytes */
#define PIC32_CFD1FIFOSTA1_TFNRFNIF 0x00000001u /* TX: not full */
#define PIC32_CFD1FIFOCON2_TFNRFNIE 0x00000001u /* RX: interrupt while not empty */
#define PIC32_CFD1FIFOCON2_UINC 0x00000100u
#define PIC32_CFD1FIFOCON2_FSIZE_POS 24u
#define PIC32_CFD1FIFOSTA2_TFNRFNIF 0x00000001u /* RX: not empty */
#define PIC32_CFD1FIFOSTA2_RXOVIF 0x00000008u
#define PIC32_CFD1FLTCON0_F0BP 0x0000001Fu /* filter 0 -> FIFO number */
#define PIC32_CFD1FLTCON0_FLTEN0 0x00000080u
/* Message object header, word 1 (T1/R1), in message RAM (FRM §56 / MCP2517FD data sheet) */
#define PIC32_CFD_OBJ_DLC_MASK 0xFu
#define PIC32_CFD_OBJ_IDE (1u << 4)
#define PIC32_CFD_OBJ_RTR (1u << 5)
#define PIC32_CFD_OBJ_FDF (1u << 7)

/* --- Timer 2 and output compare 1..4 (PWM) -------------------------------------------------- */
#define PIC32_T2CON 0xBF820200u
#define PIC32_TMR2 0xBF820210u
#define PIC32_PR2 0xBF820220u
#define PIC32_T2CON_ON 0x00008000u /* TCKPS = 0 (1:1), TCS = 0 (PBCLK3) */
#define PIC32_OC1CON 0xBF824000u
#define PIC32_OC1R 0xBF824010u
#define PIC32_OC1RS 0xBF824020u
#define PIC32_OC2CON 0xBF824200u
#define PIC32_OC2R 0xBF824210u
#define PIC32_OC2RS 0xBF824220u
#define PIC32_OC3CON 0xBF824400u
#define PIC32_OC3R 0xBF824410u
#define PIC32_OC3RS 0xBF824420u
#define PIC32_OC4CON 0xBF824600u
#define PIC32_OC4R 0xBF824610u
#define PIC32_OC4RS 0xBF824620u
#define PIC32_OC1CON_ON 0x00008000u /* the same bits in OC2CON..OC4CON (checked alike) */
#define PIC32_OC1CON_OCM 0x00000007u
#define PIC32_OC1CON_OCTSEL 0x00000008u /* 0: timer 2 */
#define PIC32_OCM_PWM 0x6u /* OCM = 110: PWM mode, fault pin disabled (DS60001519 §17) */

/* --- ADC (ADCHS): shared core ADC7, software-triggered single conversion -------------------- */
#define PIC32_ADCCON1 0xBF887000u
#define PIC32_ADCCON2 0xBF887010u
#define PIC32_ADCCON3 0xBF887020u
#define PIC32_ADCDSTAT1 0xBF8870C0u /* ARDYn, n = 0..31 */
#define PIC32_ADCDSTAT2 0xBF8870D0u /* ARDYn, n = 32..63 at bit n - 32 */
#define PIC32_ADCANCON 0xBF887400u
#define PIC32_ADCDATA0 0xBF887600u /* ADCDATAn = ADCDATA0 + n * PIC32_ADCDATA_STRIDE */
#define PIC32_ADCDATA_STRIDE 0x10u
#define PIC32_ADC7CFG 0xBF887D70u
#define PIC32_DEVADC7 0xBFC45018u /* factory calibration of ADC7, copied to ADC7CFG */
#define PIC32_ADCCON1_ON 0x00008000u
#define PIC32_ADCCON2_BGVRRDY 0x80000000u
#define PIC32_ADCCON3_ADINSEL 0x0000003Fu
#define PIC32_ADCCON3_RQCNVRT 0x00000100u
#define PIC32_ADCCON3_DIGEN7 0x00800000u
#define PIC32_ADCANCON_ANEN7 0x00000080u
#define PIC32_ADCANCON_WKRDY7 0x00008000u
/* The analog inputs that exist: AN0..AN27 (ADCDSTAT1), AN33..AN41 and AN45..AN53 (ADCDSTAT2). */
#define PIC32_ADCDSTAT1_ARDY_ALL 0x0FFFFFFFu
#define PIC32_ADCDSTAT2_ARDY_ALL 0x003FE3FEu
#define PIC32_ADC_BITS 12u

/* --- Ports: pins used digitally (their analog function switched off) ------------------------ */
#define PIC32_ANSELA 0xBF860000u
#define PIC32_ANSELA_ANSA4 0x00000010u  /* RA4: U6TX */
#define PIC32_ANSELA_ANSA15 0x00008000u /* RA15: U6RX */
#define PIC32_ANSELE 0xBF860400u
#define PIC32_ANSELE_ANSE0 0x00000001u  /* RE0: C1TX */
#define PIC32_ANSELE_ANSE14 0x00004000u /* RE14: C1RX */
#define PIC32_TRISD 0xBF860310u
#define PIC32_TRISD_TRISD5 0x00000020u /* RD5: debug pin (digital only: no ANSD5 on this part) */
#define PIC32_LATD 0xBF860330u
#define PIC32_LATD_LATD5 0x00000020u

/* --- Peripheral pin select (register addresses from the DFP; pin/function codes from
 *     Microchip's Harmony configuration of the MCM Curiosity Pro, not in the DFP header) ----- */
#define PIC32_U6RXR 0xBF80148Cu
#define PIC32_C1RXR 0xBF8014C4u
#define PIC32_RPA4R 0xBF801610u
#define PIC32_RPE0R 0xBF801700u
#define PIC32_PPS_U6RX_CODE 13u /* U6RXR input code of the board's U6RX pin (RPA15) */
#define PIC32_PPS_C1RX_CODE 8u  /* C1RXR input code of the board's C1RX pin (RPE14) */
#define PIC32_PPS_U6TX_CODE 11u /* RPA4R output code of U6TX */
#define PIC32_PPS_C1TX_CODE 12u /* RPE0R output code of C1TX */

/* --- Configuration words (lower boot alias; fields as configuration.data names them) -------- */
#define PIC32_DEVCFG3 0xBFC03FC0u
#define PIC32_DEVCFG2 0xBFC03FC4u
#define PIC32_DEVCFG1 0xBFC03FC8u
#define PIC32_DEVCFG0 0xBFC03FCCu
/* DEVCFG3: IOL1WAY = OFF (PPS may be rewritten while bringing up); the rest at the default. */
#define PIC32_DEVCFG3_IOL1WAY 0x20000000u
#define PIC32_DEVCFG3_IOL1WAY_OFF 0x00000000u
/* DEVCFG2: SPLL = FRC (8 MHz) / 1 * 60 / 4 = 120 MHz, VCO 480 MHz; UPLLEN, BORSEL default. */
#define PIC32_DEVCFG2_FPLLIDIV 0x00000007u
#define PIC32_DEVCFG2_FPLLIDIV_DIV_1 0x00000000u
#define PIC32_DEVCFG2_FPLLRNG 0x00000070u
#define PIC32_DEVCFG2_FPLLRNG_RANGE_5_10_MHZ 0x00000010u
#define PIC32_DEVCFG2_FPLLICLK 0x00000080u
#define PIC32_DEVCFG2_FPLLICLK_PLL_FRC 0x00000080u
#define PIC32_DEVCFG2_FPLLMULT 0x00007F00u
#define PIC32_DEVCFG2_FPLLMULT_MUL_60 0x00003B00u
#define PIC32_DEVCFG2_FPLLODIV 0x00070000u
#define PIC32_DEVCFG2_FPLLODIV_DIV_4 0x00020000u
/* DEVCFG1: FNOSC = SPLL; clock switching and fail-safe monitor on; watchdog off at reset (the
 * firmware enables it), period PS256, non-window; deadman timer off (never cleared here). */
#define PIC32_DEVCFG1_FNOSC 0x00000007u
#define PIC32_DEVCFG1_FNOSC_SPLL 0x00000001u
#define PIC32_DEVCFG1_FCKSM 0x0000C000u
#define PIC32_DEVCFG1_FCKSM_CSECME 0x0000C000u
#define PIC32_DEVCFG1_WDTPS 0x001F0000u
#define PIC32_DEVCFG1_WDTPS_PS256 0x00080000u
#define PIC32_DEVCFG1_WINDIS 0x00400000u
#define PIC32_DEVCFG1_WINDIS_NORMAL 0x00400000u
#define PIC32_DEVCFG1_FWDTEN 0x00800000u
#define PIC32_DEVCFG1_FWDTEN_OFF 0x00000000u
#define PIC32_DEVCFG1_FDMTEN 0x80000000u
#define PIC32_DEVCFG1_FDMTEN_OFF 0x00000000u
/* DEVCFG0: background debugger off, JTAG off, ICSP on PGEC1/PGED1, boot ISA MIPS32. */
#define PIC32_DEVCFG0_DEBUG 0x00000003u
#define PIC32_DEVCFG0_DEBUG_OFF 0x00000003u
#define PIC32_DEVCFG0_JTAGEN 0x00000004u
#define PIC32_DEVCFG0_JTAGEN_OFF 0x00000000u
#define PIC32_DEVCFG0_ICESEL 0x00000018u
#define PIC32_DEVCFG0_ICESEL_ICS_PGx1 0x00000018u
#define PIC32_DEVCFG0_BOOTISA 0x00000040u
#define PIC32_DEVCFG0_BOOTISA_MIPS32 0x00000040u

/* The words: every field not named above keeps its erased (default, all-ones) value. */
#define PIC32_CFG_SET(word, mask, value) (((word) & ~(uint32_t)(mask)) | (uint32_t)(value))
#define PIC32_DEVCFG3_WORD PIC32_CFG_SET(0xFFFFFFFFu, PIC32_DEVCFG3_IOL1WAY, PIC32_DEVCFG3_IOL1WAY_OFF)
#define PIC32_DEVCFG2_WORD                                                                         \
    PIC32_CFG_SET(PIC32_CFG_SET(PIC32_CFG_SET(PIC32_CFG_SET(PIC32_CFG_SET(0xFFFFFFFFu,             \
        PIC32_DEVCFG2_FPLLIDIV, PIC32_DEVCFG2_FPLLIDIV_DIV_1),                                     \
        PIC32_DEVCFG2_FPLLRNG, PIC32_DEVCFG2_FPLLRNG_RANGE_5_10_MHZ),                              \
        PIC32_DEVCFG2_FPLLICLK, PIC32_DEVCFG2_FPLLICLK_PLL_FRC),                                   \
        PIC32_DEVCFG2_FPLLMULT, PIC32_DEVCFG2_FPLLMULT_MUL_60),                                    \
        PIC32_DEVCFG2_FPLLODIV, PIC32_DEVCFG2_FPLLODIV_DIV_4)
#define PIC32_DEVCFG1_WORD                                                                         \
    PIC32_CFG_SET(PIC32_CFG_SET(PIC32_CFG_SET(PIC32_CFG_SET(PIC32_CFG_SET(PIC32_CFG_SET(          \
        0xFFFFFFFFu, PIC32_DEVCFG1_FNOSC, PIC32_DEVCFG1_FNOSC_SPLL),                               \
        PIC32_DEVCFG1_FCKSM, PIC32_DEVCFG1_FCKSM_CSECME),                                          \
        PIC32_DEVCFG1_WDTPS, PIC32_DEVCFG1_WDTPS_PS256),                                           \
        PIC32_DEVCFG1_WINDIS, PIC32_DEVCFG1_WINDIS_NORMAL),                                        \
        PIC32_DEVCFG1_FWDTEN, PIC32_DEVCFG1_FWDTEN_OFF),                                           \
        PIC32_DEVCFG1_FDMTEN, PIC32_DEVCFG1_FDMTEN_OFF)
#define PIC32_DEVCFG0_WORD                                                                         \
    PIC32_CFG_SET(PIC32_CFG_SET(PIC32_CFG_SET(PIC32_CFG_SET(0xFFFFFFFFu,                           \
        PIC32_DEVCFG0_DEBUG, PIC32_DEVCFG0_DEBUG_OFF),                                             \
        PIC32_DEVCFG0_JTAGEN, PIC32_DEVCFG0_JTAGEN_OFF),                                           \
        PIC32_DEVCFG0_ICESEL, PIC32_DEVCFG0_ICESEL_ICS_PGx1),                                      \
        PIC32_DEVCFG0_BOOTISA, PIC32_DEVCFG0_BOOTISA_MIPS32)

#endif /* PIC32MK_REGS_H */
